# One folder per concern of librtw; each adds its sources and the libraries it uses.
add_subdirectory(io)
add_subdirectory(cli)
add_subdirectory(align)
add_subdirectory(plot)
add_subdirectory(dsp)
add_subdirectory(synth)
add_subdirectory(nn)
add_subdirectory(model)
