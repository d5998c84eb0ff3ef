# The install as an ECU project sees it: `cmake --install` into a fresh prefix, then a project
# outside this tree finds the package, links empc::runtime, builds the example ECU loop and runs it
# on a seed blob. Its output must equal the in-tree example's, line for line.
add_test(NAME install_find_package_ecu_loop
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work
                 -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -DC_COMPILER=${CMAKE_C_COMPILER}
                 -DSANITIZE=${EMPC_SANITIZE}
                 -DEXAMPLE=${PROJECT_SOURCE_DIR}/runtime/examples/ecu_loop.c
                 -DBLOB=${PROJECT_SOURCE_DIR}/fuzz/corpus/valid_f64_depth3.blob
                 -DINPUTS=${PROJECT_SOURCE_DIR}/runtime/examples/inputs.csv
                 -DREFERENCE=$<TARGET_FILE:empc_ecu_loop>
                 -DVERSION=${PROJECT_VERSION}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_and_use.cmake)
set_tests_properties(install_find_package_ecu_loop PROPERTIES TIMEOUT 120)
