# libmemrt for other projects: the installed CMake package and pkg-config
# file, used by a build outside this tree (install.sh).
# MEMRT_STATIC_DEPS (runtime/CMakeLists.txt): ON when SUNDIALS, KLU,
# libsz and zlib are linked from their archives, and then the programs
# must load nothing but glibc's libraries.
get_property(_static GLOBAL PROPERTY MEMRT_STATIC_DEPS)
if(NOT _static)
  set(_static OFF)
endif()
add_test(NAME install.export
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work ${_static})
set_tests_properties(install.export PROPERTIES TIMEOUT 300 LABELS nosan)
