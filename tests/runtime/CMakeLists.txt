# Runtime numerical test suite: hand-written problems (tp_*.c, written as
# memc would emit them) and one executable per test.  Every test asserts
# numbers against an independent truth and prints what it measured.
set(TU_PROBLEMS mathieu bratu bratu_s bratu_up layer pole three tether nanrhs buckle cubic stage)

add_library(memrt_testprobs STATIC
  testutil.c tp_mathieu.c tp_bratu.c tp_layer.c tp_pole.c tp_three.c tp_tether.c
  tp_nanrhs.c tp_buckle.c tp_cubic.c tp_stage.c)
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

# Tests that run the solver: executable rt_test_<name> from test_<name>.c;
# rt_case adds one ctest of it with arguments.
function(rt_exe name)
  add_executable(rt_test_${name} test_${name}.c testsolve.c)
  target_compile_options(rt_test_${name} PRIVATE ${MEMC_WARNINGS})
  target_link_libraries(rt_test_${name} PRIVATE memrt_testprobs memrt GSL::gsl)
endfunction()
function(rt_case test exe labels)
  add_test(NAME runtime.${test} COMMAND rt_test_${exe} ${ARGN})
  set_tests_properties(runtime.${test} PROPERTIES LABELS "${labels}"
                       TIMEOUT 60)
endfunction()

foreach(t mathieu order layer three sweep_nan stage finite dscale hump skipend)
  rt_exe(${t})
  rt_case(${t} ${t} runtime)
endforeach()
# the finiteness check reads colloc's internals
target_include_directories(rt_test_finite PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_include_directories(rt_test_dscale PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
rt_case(order.mirk6 order runtime mirk6)
# mirk6's defect estimate against a long double reimplementation, and
# Newton's use of the guess's residual (colloc.c, newton.c internals)
rt_exe(defect)
target_include_directories(rt_test_defect PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
foreach(p mathieu three tether bratu)
  rt_case(defect.ext.${p} defect runtime ext ${p})
endforeach()
rt_case(defect.guess defect runtime guess)
rt_case(defect.chord defect runtime chord)
# grading at a singular end / an end layer (mesh.c): closed forms, passes
rt_exe(grade)
foreach(c pole.mirk6 pole.lobatto3 layer.lobatto3)
  rt_case(grade.${c} grade runtime ${c})
endforeach()
# the integral outputs' order against closed forms (outputs.c)
rt_exe(quad)
# (the stage cache with a non-finite stage: mrt_outputs_cached)
target_include_directories(rt_test_quad PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
rt_case(quad.lobatto3 quad runtime lobatto3)
rt_case(quad.mirk6 quad runtime mirk6)
rt_case(quad.mirk6_nomax quad runtime mirk6 nomax)
rt_exe(fold)
foreach(mode up down upper s buckle jump jump_default reuse)
  rt_case(fold.${mode} fold runtime ${mode})
endforeach()
rt_exe(cont)
# mrt_cont_same_event, the rule of a proportional output (cont.c)
target_include_directories(rt_test_cont PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
foreach(mode bratu cubic buckle switch final coarsen proportional refine)
  rt_case(cont.${mode} cont runtime ${mode})
  rt_case(cont.${mode}.mirk6 cont runtime ${mode})
  set_tests_properties(runtime.cont.${mode}.mirk6 PROPERTIES
                       ENVIRONMENT MEMRT_TEST_SCHEME=mirk6)
endforeach()
rt_exe(tether)
rt_case(tether tether runtime full)
rt_case(tether_quick tether runtime quick)

# The collocation Jacobian of every scheme against differences of the
# residual (the private interfaces of runtime/src).
rt_exe(scheme_jac)
target_include_directories(rt_test_scheme_jac PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
foreach(s lobatto3 mirk6)
  foreach(p bratu mathieu three)
    rt_case(scheme_jac.${s}.${p} scheme_jac runtime ${s} ${p})
  endforeach()
  rt_case(scheme_jac.${s}.tether scheme_jac runtime ${s} tether fine)
  rt_case(scheme_jac.${s}.bratu_border scheme_jac runtime ${s} bratu border)
  rt_case(scheme_jac.${s}.cubic_border scheme_jac runtime ${s} cubic border)
  rt_case(scheme_jac.${s}.buckle_border scheme_jac runtime ${s} buckle border)
  # rhs_fused (ABI 4): the runtime's fused paths, bitwise the plain ones
  rt_case(scheme_jac.${s}.three_fused scheme_jac runtime ${s} three fused)
  rt_case(scheme_jac.${s}.tether_fused scheme_jac runtime ${s} tether fine fused)
  rt_case(scheme_jac.${s}.bratu_border_fused scheme_jac runtime ${s} bratu border fused)
  # rhs_jmask (ABI 5): mirk6's products over the pattern, bitwise the scan
  rt_case(scheme_jac.${s}.three_jmask scheme_jac runtime ${s} three jmask)
  rt_case(scheme_jac.${s}.tether_jmask scheme_jac runtime ${s} tether fine jmask)
  rt_case(scheme_jac.${s}.bratu_border_jmask scheme_jac runtime ${s} bratu border jmask)
endforeach()
# mirk6 against lobatto3 and a converged reference on the tether sweep
rt_exe(scheme_agree)
rt_case(scheme_agree scheme_agree runtime)
# three tether sweeps (2 s of CPU; much more wall time on a loaded machine)
set_tests_properties(runtime.scheme_agree PROPERTIES TIMEOUT 240)
# The structured linear solver (runtime/src/linsol_abd.c) against a dense
# LU and KLU; it uses the runtime's internal interfaces.
add_executable(rt_test_linsol test_linsol.c testsolve.c)
target_compile_options(rt_test_linsol PRIVATE ${MEMC_WARNINGS})
target_include_directories(rt_test_linsol PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_link_libraries(rt_test_linsol PRIVATE memrt_testprobs memrt)
# The sweep's predictor (sweep.c) against closed forms.
add_executable(rt_test_predict test_predict.c testsolve.c)
target_compile_options(rt_test_predict PRIVATE ${MEMC_WARNINGS})
target_include_directories(rt_test_predict PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_link_libraries(rt_test_predict PRIVATE memrt_testprobs memrt)
rt_case(predict predict runtime)
# Unit tests of runtime/src's private functions, without the solver's
# test problems: executable rt_test_<name> from test_<name>.c, one ctest.
function(rt_unit name)
  add_executable(rt_test_${name} test_${name}.c)
  target_compile_options(rt_test_${name} PRIVATE ${MEMC_WARNINGS})
  target_include_directories(rt_test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
  target_link_libraries(rt_test_${name} PRIVATE memrt m)
  rt_case(${name} ${name} runtime)
endfunction()
# The hinted interval search (solution.c) against a scan and the search.
rt_unit(interval)
# The continuity test's one-pass secants and the arclength row's base
# (arc.c) against mrt_arc_secant and the base's values, bitwise.
rt_unit(arc)
foreach(mode random colloc fallback alloc newton)
  rt_case(linsol.${mode} linsol runtime ${mode})
endforeach()
# Points of a sweep without a tangent of their own (sweep.c): the branch
# point of the buckling problem at every alignment, the Bratu branch; the
# mesh adapted ahead (mrt_solver_premesh), and coarsened from a mesh finer
# than the tolerance needs.
rt_exe(skip)
target_include_directories(rt_test_skip PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
foreach(mode buckle bratu premesh coarsen)
  rt_case(skip.${mode} skip runtime ${mode})
endforeach()
