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
