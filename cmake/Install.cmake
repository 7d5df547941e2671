# `cmake --install build --prefix P`: programs, man pages, headers, librtw and a package config
# so that another CMake project can find_package(rtw).
include(CMakePackageConfigHelpers)
install(TARGETS rtw EXPORT rtwTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/rtw DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/rtw/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rtw)
install(EXPORT rtwTargets NAMESPACE rtw:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtw)
configure_package_config_file(cmake/rtwConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/rtwConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtw)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rtwConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rtwConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rtwConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtw)
