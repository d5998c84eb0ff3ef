# MPC formulations condensed into mpQPs, DARE, move blocking, reduction, trees, the controller blob.
# It links the C runtime for the blob layout and CRC-32, so writer and reader share one definition.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
add_library(empc_explicit STATIC ${sources})
target_link_libraries(empc_explicit PUBLIC empc_mpqp empc_grids empc_runtime)
empc_warnings(empc_explicit)
