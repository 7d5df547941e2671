# Bytes in and out: files, standard streams, temporary output renamed on success; JSON text;
# the `key: value` lines of the text formats.
target_sources(rtw PRIVATE io.cpp json.cpp keyvalues.cpp)
