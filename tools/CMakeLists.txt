# Everything the empc program does lives in the empc_tools library (so tests can call it);
# the executable is only main().
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
list(FILTER sources EXCLUDE REGEX "/cli/main\\.cpp$")
list(FILTER sources EXCLUDE REGEX "/bench/")
add_library(empc_tools STATIC ${sources})
target_link_libraries(empc_tools PUBLIC empc_explicit empc_grids empc_mpqp empc_runtime empc_common
                      NLopt::nlopt Boost::boost CLI11::CLI11)
target_compile_definitions(empc_tools PUBLIC EMPC_VERSION="${PROJECT_VERSION}"
                           EMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
empc_warnings(empc_tools)

add_executable(empc cli/main.cpp)
target_link_libraries(empc PRIVATE empc_tools)
empc_warnings(empc)
# The demo's grid cache depends on the code that builds the grid: key it on that code.
empc_source_hash(empc_tools EMPC_GRID_CODE_HASH ${PROJECT_SOURCE_DIR}/grids
                 ${PROJECT_SOURCE_DIR}/tools/engine)
