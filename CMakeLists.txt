cmake_minimum_required(VERSION 3.20)
project(empc VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Explicit MPC compiler for diesel engine air-path control")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(EMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EMPC_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(EMPC_BENCHMARKS "Build the Google Benchmark programs" ON)

# Every dependency comes from the system (Debian packages); nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
if(EMPC_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(GNUInstallDirs)
include(cmake/empc_warnings.cmake)

if(EMPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(runtime)
add_subdirectory(common)
add_subdirectory(mpqp)
add_subdirectory(grids)
add_subdirectory(explicit)
add_subdirectory(tools)
include(cmake/empc_install.cmake)
if(EMPC_BENCHMARKS)
  add_subdirectory(bench)
endif()

enable_testing()
add_subdirectory(tests)
