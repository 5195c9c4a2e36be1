# Test suites, one folder per area; each adds its own ctest entries.
# Label "nosan" marks tests too slow or meaningless under the sanitizers.
foreach(sub runtime cli compiler emit specs geometries plot install shell)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
