# The generic mpQP: problem, online dense QP, offline solver, partition, polytope operations, checks.
empc_folder_sources(sources ${CMAKE_CURRENT_SOURCE_DIR} "*.cpp")
add_library(empc_mpqp STATIC ${sources})
target_link_libraries(empc_mpqp PUBLIC empc_common Eigen3::Eigen CGAL::CGAL Boost::boost)
empc_warnings(empc_mpqp)
