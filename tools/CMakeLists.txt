# One thin main per program: options, streams, a call into librtw, errors.
function(rtw_add_tool name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rtw::rtw)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

rtw_add_tool(rtw-convert)
rtw_add_tool(rtw-info)
rtw_add_tool(rtw-compare)
rtw_add_tool(rtw-qcar)
