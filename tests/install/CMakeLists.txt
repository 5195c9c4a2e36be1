# libmemrt for other projects: the installed CMake package and pkg-config
# file, used by a build outside this tree (install.sh).
add_test(NAME install.export
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(install.export PROPERTIES TIMEOUT 300 LABELS nosan)
