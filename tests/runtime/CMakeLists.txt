# Runtime numerical test suite: hand-written problems (tp_*.c, written as
# memc would emit them) and one executable per test.  Every test asserts
# numbers against an independent truth and prints what it measured.
set(TU_PROBLEMS mathieu bratu bratu_s layer three tether nanrhs buckle)

add_library(memrt_testprobs STATIC
  testutil.c tp_mathieu.c tp_bratu.c tp_layer.c tp_three.c tp_tether.c
  tp_nanrhs.c tp_buckle.c)
# Only the header: the Jacobian checks must build even while the solver
# is being written.
target_include_directories(memrt_testprobs PUBLIC
  ${PROJECT_SOURCE_DIR}/runtime/include ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(memrt_testprobs PRIVATE ${MEMC_WARNINGS})
target_link_libraries(memrt_testprobs PUBLIC m)

add_executable(rt_test_jac test_jac.c)
target_compile_options(rt_test_jac PRIVATE ${MEMC_WARNINGS})
target_link_libraries(rt_test_jac PRIVATE memrt_testprobs)
foreach(p ${TU_PROBLEMS})
  add_test(NAME runtime.jac.${p} COMMAND rt_test_jac ${p})
  set_tests_properties(runtime.jac.${p} PROPERTIES LABELS "runtime")
endforeach()
add_test(NAME runtime.jac.selftest COMMAND rt_test_jac selftest)
set_tests_properties(runtime.jac.selftest PROPERTIES LABELS "runtime")
# the tether away from the flat guess's parameters as well
add_test(NAME runtime.jac.tether_z100 COMMAND rt_test_jac tether z=100 g=20)
set_tests_properties(runtime.jac.tether_z100 PROPERTIES LABELS "runtime")

# Tests that run the solver: name -> source test_<name>.c; extra labels.
function(rt_test name)
  add_executable(rt_test_${name} test_${name}.c testsolve.c)
  target_compile_options(rt_test_${name} PRIVATE ${MEMC_WARNINGS})
  target_link_libraries(rt_test_${name} PRIVATE memrt_testprobs memrt)
  add_test(NAME runtime.${name} COMMAND rt_test_${name} ${ARGN})
  set_tests_properties(runtime.${name} PROPERTIES LABELS "runtime")
endfunction()
foreach(t mathieu order layer three tether sweep_nan fold)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.c)
    rt_test(${t})
  endif()
endforeach()
