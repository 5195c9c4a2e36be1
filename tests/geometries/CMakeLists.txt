# Geometry tests: compile each shipped spec with memc and check its runs
# against closed forms, the analytic tube force, force balance and mesh
# convergence (cases.txt; runner check.sh).
set(GEO_CASES
  tube tube_rest
  cap cap_rest
  tube tube_mesh
  cap cap_mesh
  pull pull
  pull pull_helfrich
  tubule tubule_rest
  tubule tubule_mesh
  base base_rest
  base base_mesh
  base_free base_free_rest
  base_free base_free_mesh
  base base_stage_fail
  tubule tubule_yp200
  tube tube_scipy
  cap cap_scipy)
list(LENGTH GEO_CASES n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET GEO_CASES ${i} spec)
  list(GET GEO_CASES ${j} case)
  add_test(NAME geometry.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:memc>
            ${PROJECT_SOURCE_DIR}/specs/${spec}.mem
            ${CMAKE_CURRENT_BINARY_DIR}/${case}
            ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt ${case})
  set_tests_properties(geometry.${case} PROPERTIES TIMEOUT 600)
endforeach()
