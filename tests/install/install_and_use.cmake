# Run by CTest (tests/install/CMakeLists.txt): installs the build into WORK/prefix, builds the
# consumer project against it and compares its ECU loop with the in-tree one.
cmake_minimum_required(VERSION 3.20)

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK}")
set(prefix "${WORK}/prefix")
run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")

foreach(f bin/empc include/empc/empc.h include/empc/blob_format.h
          share/empc/data/engine/wahlstrom_eriksson_2011.json)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()
run("installed empc --version" "${prefix}/bin/empc" --version)
if(NOT out MATCHES "empc ${VERSION}")
  message(FATAL_ERROR "installed empc --version printed '${out}', expected 'empc ${VERSION}'")
endif()

# The sanitizer build's runtime is instrumented: the consumer must link the sanitizers' runtimes.
set(flags "")
if(SANITIZE)
  set(flags "-fsanitize=address,undefined")
endif()
run("configuring the consumer project" ${CMAKE_COMMAND} -S "${CONSUMER}" -B "${WORK}/consumer"
    -G "${GENERATOR}" -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_C_FLAGS=${flags}
    -DCMAKE_EXE_LINKER_FLAGS=${flags} -DCMAKE_PREFIX_PATH=${prefix}
    -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON -DEMPC_WANTED_VERSION=${VERSION}
    -DEMPC_EXAMPLE=${EXAMPLE})
run("building the consumer project" ${CMAKE_COMMAND} --build "${WORK}/consumer")

run("the consumer's ecu_loop" "${WORK}/consumer/ecu_loop" "${BLOB}" "${INPUTS}")
set(installed "${out}")
run("the in-tree ecu_loop" "${REFERENCE}" "${BLOB}" "${INPUTS}")
if(NOT installed STREQUAL out)
  message(FATAL_ERROR "the installed runtime's ECU loop differs from the in-tree one:\n"
                      "installed:\n${installed}\nin-tree:\n${out}")
endif()
string(REGEX MATCHALL "\n" lines "${installed}")
list(LENGTH lines n)
if(n LESS 2)
  message(FATAL_ERROR "the ECU loop printed no samples:\n${installed}")
endif()
message(STATUS "installed package: find_package(empc) + empc::runtime ran the ECU loop (${n} lines)")
