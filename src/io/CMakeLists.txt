# Bytes in and out: files, standard streams, temporary output renamed on success; JSON text.
target_sources(rtw PRIVATE io.cpp json.cpp)
