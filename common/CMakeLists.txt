# Small shared pieces: strict JSON reading with named errors, atomic file writes, progress, parallel loops.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
add_library(empc_common STATIC ${sources})
target_include_directories(empc_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(empc_common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
empc_warnings(empc_common)
