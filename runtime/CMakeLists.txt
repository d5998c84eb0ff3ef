# The ECU runtime: plain C99, no heap, no libm beyond fabs/sqrt. Nothing else is linked in.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.c")
list(FILTER sources EXCLUDE REGEX "/(examples|checks)/")
add_library(empc_runtime STATIC ${sources})
add_library(empc::runtime ALIAS empc_runtime)
target_include_directories(empc_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# sqrt is in libm on glibc; a program that links the runtime gets it through the target (at -O0
# the compiler calls it rather than inlining it).
target_link_libraries(empc_runtime PUBLIC m)
set_target_properties(empc_runtime PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF EXPORT_NAME runtime)
target_compile_options(empc_runtime PRIVATE -pedantic -Wall -Wextra -Werror)

# The example program and the no-heap / symbol checks (CTest tests; the root enables testing
# only after this folder, so it is enabled here too).
enable_testing()
add_subdirectory(examples)
add_subdirectory(checks)
