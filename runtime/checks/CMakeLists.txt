# Checks of what the runtime promises, as CTest tests: it allocates nothing (run time, through
# wrapped allocator symbols) and needs nothing but memcpy/memset/fabs/sqrt and holds no writable
# data (link time, from the library's symbol table).
add_executable(empc_runtime_no_heap no_heap.c)
target_link_libraries(empc_runtime_no_heap PRIVATE empc_runtime)
target_link_options(empc_runtime_no_heap PRIVATE
                    -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free)
set_target_properties(empc_runtime_no_heap PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(empc_runtime_no_heap PRIVATE -Wall -Wextra -Werror)
add_test(NAME runtime_no_heap
         COMMAND empc_runtime_no_heap ${PROJECT_SOURCE_DIR}/fuzz/corpus/valid_f64_depth3.blob)
add_test(NAME runtime_no_heap_lattice
         COMMAND empc_runtime_no_heap ${PROJECT_SOURCE_DIR}/fuzz/corpus/valid_f32_lattice.blob)
add_test(NAME runtime_symbols
         COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:empc_runtime>
                 -DSANITIZE=${EMPC_SANITIZE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
