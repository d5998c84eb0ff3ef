# The ECU-style example: C99, linked against the runtime and nothing else (besides libc's stdio).
add_executable(empc_ecu_loop ecu_loop.c)
target_link_libraries(empc_ecu_loop PRIVATE empc_runtime)
set_target_properties(empc_ecu_loop PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(empc_ecu_loop PRIVATE -pedantic -Wall -Wextra -Werror)

# The example runs on a seed blob of the fuzz corpus: the 4th sample holds a NaN, so its line must
# carry the held command's flag (0x001) and the 7th, outside the grid, the clamped-rho flag.
add_test(NAME runtime_ecu_loop_example
         COMMAND empc_ecu_loop ${PROJECT_SOURCE_DIR}/fuzz/corpus/valid_f64_depth3.blob
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs.csv)
set_tests_properties(runtime_ecu_loop_example PROPERTIES
                     PASS_REGULAR_EXPRESSION "\n3,[-0-9.]+,[-0-9.]+,[-0-9.]+,[-0-9.]+,0x001\n.*\n6,[-0-9.,]+,0x0[0-9a-f][2367abef]\n")
