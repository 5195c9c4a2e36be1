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
  cap cap_scipy
  base_free_yc base_free_yc_rest
  cap cap_no_jump
  tube tube_folds
  tube tube_bad_length
  tube tube_tiny_tol
  tube tube_sweep_stops
  pull pull_loose
  pull pull_accuracy)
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

# The preparation stage's run is kept in the output file under /stages:
# the tubule's pull (61 steps to 300 nm) ends at the tube force
# 2 pi sqrt(sigma kappa) = 50.265482 pN of a tube 15 radii long (5e-4).
add_executable(geo_h5stages h5stages.c)
target_include_directories(geo_h5stages PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(geo_h5stages PRIVATE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES} m)
target_compile_options(geo_h5stages PRIVATE ${MEMC_WARNINGS})
add_test(NAME geometry.tubule_stage_h5
  COMMAND sh -c "cd '${CMAKE_CURRENT_BINARY_DIR}' && mkdir -p stage_h5 && cd stage_h5 && '$<TARGET_FILE:memc>' '${PROJECT_SOURCE_DIR}/specs/tubule.mem' -o tubule && ./tubule --quiet --sweep r_p=19:18:1 --h5 run.h5 >/dev/null && '$<TARGET_FILE:geo_h5stages>' run.h5 pull 61 300 F_axial_pN 50.265482 5e-4")

# The benchmark's tube sweep (r_p 20 -> 4 nm in 80 steps) lies on a branch
# without folds: the continuity test must keep every step at its planned
# value, halving none (it halved steps 28, 29 and 79, at the collar
# pressure's maximum and minimum, while its scales were the first
# solution's; runtime.hump).
add_test(NAME geometry.tube_sweep_no_halving
  COMMAND sh -c "cd '${CMAKE_CURRENT_BINARY_DIR}' && mkdir -p tube_no_halving && cd tube_no_halving && '$<TARGET_FILE:memc>' '${PROJECT_SOURCE_DIR}/specs/tube.mem' -o tube && ./tube --no-h5 --sweep r_p=20:4:80 >table.txt 2>err.txt; rc=$?; cat err.txt; tail -3 table.txt; [ $rc = 0 ] && ! grep -q halving err.txt")

# a spec of the compiler's valid examples whose stage continues
add_test(NAME geometry.cont_stage
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:memc>
          ${PROJECT_SOURCE_DIR}/tests/compiler/valid/cont_stage.mem
          ${CMAKE_CURRENT_BINARY_DIR}/cont_stage
          ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt cont_stage)
set_tests_properties(geometry.cont_stage PROPERTIES TIMEOUT 600)

# branch points and --switch on a spec (tests/specs/elastica.mem)
add_test(NAME geometry.elastica
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:memc>
          ${PROJECT_SOURCE_DIR}/tests/specs/elastica.mem
          ${CMAKE_CURRENT_BINARY_DIR}/elastica
          ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt elastica)
set_tests_properties(geometry.elastica PROPERTIES TIMEOUT 600)
