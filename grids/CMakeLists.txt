# The operating-point grid, LPV tables, set-point and feedforward maps, tuning regions, identification.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
add_library(empc_grids STATIC ${sources})
target_link_libraries(empc_grids PUBLIC empc_common Eigen3::Eigen NLopt::nlopt)
empc_warnings(empc_grids)
