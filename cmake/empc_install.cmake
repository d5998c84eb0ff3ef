# `cmake --install`: the runtime (static library and headers) for ECU projects, the empc program
# with the shipped data files it falls back to, and a CMake package: find_package(empc) gives the
# imported target empc::runtime.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(EMPC_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/empc")

install(TARGETS empc_runtime EXPORT empcTargets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(DIRECTORY runtime/include/empc DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(TARGETS empc RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
# The program finds its default engine, cycle and config beside its folder in share/empc/
# (tools/engine/engine_parameters.cpp, locate()).
install(DIRECTORY data/engine data/cycles data/config
        DESTINATION "${CMAKE_INSTALL_DATADIR}/empc/data")

install(EXPORT empcTargets NAMESPACE empc:: DESTINATION "${EMPC_INSTALL_CMAKEDIR}")
configure_package_config_file(cmake/empcConfig.cmake.in
                              "${PROJECT_BINARY_DIR}/empcConfig.cmake"
                              INSTALL_DESTINATION "${EMPC_INSTALL_CMAKEDIR}")
# 0.x: a minor version may change the blob format or the API, so only the same minor matches.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/empcConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/empcConfig.cmake" "${PROJECT_BINARY_DIR}/empcConfigVersion.cmake"
        DESTINATION "${EMPC_INSTALL_CMAKEDIR}")
