# One folder per concern of librtw; each adds its sources and the libraries it uses.
add_subdirectory(io)
add_subdirectory(cli)
add_subdirectory(model)
