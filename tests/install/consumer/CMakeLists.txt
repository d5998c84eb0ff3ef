# A stand-in for an ECU project: it knows empc only through its installed CMake package.
cmake_minimum_required(VERSION 3.20)
project(ecu_consumer LANGUAGES C)

find_package(empc ${EMPC_WANTED_VERSION} EXACT REQUIRED CONFIG)

add_executable(ecu_loop ${EMPC_EXAMPLE})
target_link_libraries(ecu_loop PRIVATE empc::runtime)
set_target_properties(ecu_loop PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(ecu_loop PRIVATE -pedantic -Wall -Wextra -Werror)
