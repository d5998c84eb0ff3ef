# Warnings are errors on the project's own code (not on system headers, which CMake passes as -isystem).
function(empc_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  # GCC 12's -Wrestrict fires falsely inside libstdc++'s std::string concatenation at -O2/-O3
  # (GCC bugs 105329 and 105651, fixed in GCC 13); it says nothing about our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-restrict>)
    # Under the sanitizers' instrumentation GCC 12 also reports -Wmaybe-uninitialized inside
    # libstdc++'s std::regex / std::function moves (from gtest's headers), a false positive of the
    # same family; the Release build keeps the warning.
    if(EMPC_SANITIZE)
      target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
    endif()
  endif()
endfunction()

# One library per folder: every .cpp (or .c) below the folder, except main files, is compiled in.
# CONFIGURE_DEPENDS lets a new file join the build without editing CMake.
function(empc_folder_sources out folder pattern)
  file(GLOB_RECURSE files CONFIGURE_DEPENDS "${folder}/${pattern}")
  set(${out} ${files} PARENT_SCOPE)
endfunction()

# empc_source_hash(target NAME dir...): a generated header <NAME_lowercase>.h on the target's
# private include path defining NAME as the SHA-256 of every .cpp/.hpp/.h/.c in the folders.
# Rebuilt whenever one of them changes (caches key on it; see explicit/compile_grid.cpp).
function(empc_source_hash target name)
  set(files "")
  foreach(dir IN LISTS ARGN)
    file(GLOB_RECURSE found CONFIGURE_DEPENDS "${dir}/*.cpp" "${dir}/*.hpp" "${dir}/*.h" "${dir}/*.c")
    list(APPEND files ${found})
  endforeach()
  list(SORT files)
  string(TOLOWER "${name}" base)
  set(gen "${CMAKE_CURRENT_BINARY_DIR}/generated")
  string(REPLACE ";" "\n" lines "${files}")
  file(WRITE "${gen}/${base}.files" "${lines}\n")
  add_custom_command(
    OUTPUT "${gen}/${base}.h"
    COMMAND ${CMAKE_COMMAND} -DLIST_FILE=${gen}/${base}.files -DOUT=${gen}/${base}.h -DNAME=${name}
            -P "${PROJECT_SOURCE_DIR}/cmake/source_hash.cmake"
    DEPENDS ${files} "${PROJECT_SOURCE_DIR}/cmake/source_hash.cmake"
    COMMENT "Hashing the sources behind ${name}"
    VERBATIM)
  target_sources(${target} PRIVATE "${gen}/${base}.h")
  target_include_directories(${target} PRIVATE "${gen}")
endfunction()
