# MPC formulations condensed into mpQPs, DARE, move blocking, reduction, trees, the controller blob.
# It links the C runtime for the blob layout and CRC-32, so writer and reader share one definition.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
add_library(empc_explicit STATIC ${sources})
target_link_libraries(empc_explicit PUBLIC empc_mpqp empc_grids empc_runtime)
empc_warnings(empc_explicit)
# The compile cache's entries depend on the solver's and the compiler's code: key them on it.
empc_source_hash(empc_explicit EMPC_COMPILER_CODE_HASH ${PROJECT_SOURCE_DIR}/mpqp
                 ${PROJECT_SOURCE_DIR}/explicit)
