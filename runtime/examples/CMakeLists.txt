# The ECU-style example: C99, linked against the runtime and nothing else (besides libc's stdio).
add_executable(empc_ecu_loop ecu_loop.c)
target_link_libraries(empc_ecu_loop PRIVATE empc_runtime)
set_target_properties(empc_ecu_loop PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(empc_ecu_loop PRIVATE -pedantic -Wall -Wextra -Werror)
