# Back-end tests (docs/compiler.md, "Tests"):
#   emit.passes           unit tests of dag/simplify/diff/cse
#   emit.step             step/window lowered and differentiated: closed
#                         forms, overflow, one exp per step (test_step.c)
#   emit.jac.NAME         every Jacobian of a generated problem against
#                         central finite differences (jaccheck.c), for the
#                         hand-built model and every spec in specs/,
#                         tests/specs/, tests/compiler/valid/, tests/emit/
#   emit.golden.NAME      memc --emit-c output equals tests/emit/NAME.c.golden
#                         (handmodel: the hand-built model's C)
#   emit.generated.NAME   generated/NAME.c is what memc emits for specs/NAME.mem
#   emit.solve.NAME       the compiled spec solves to the known outputs of
#                         expected.txt
#   emit.fused.NAME       specs/NAME.mem's default run gives bitwise the same
#                         steps with and without rhs_fused (fusedsame.c)
#   emit.cli              memc's own options and errors (cli_cases.txt)
#   emit.driver           memc builds a runnable executable that solves
#   emit.install          the same with memc installed by cmake --install
set(_rtinc ${PROJECT_SOURCE_DIR}/runtime/include)

add_executable(emit_test_passes test_passes.c)
target_compile_options(emit_test_passes PRIVATE ${MEMC_WARNINGS})
target_link_libraries(emit_test_passes PRIVATE memccore)
add_test(NAME emit.passes COMMAND emit_test_passes)

# A C file compiled with -DMEMC_NO_MAIN next to jaccheck.c, as a test.
function(memc_jac_test name csrc)
  add_executable(emit_jac_${name} jaccheck.c ${csrc})
  target_compile_definitions(emit_jac_${name} PRIVATE MEMC_NO_MAIN)
  target_compile_options(emit_jac_${name} PRIVATE ${MEMC_WARNINGS})
  target_include_directories(emit_jac_${name} PRIVATE ${_rtinc})
  target_link_libraries(emit_jac_${name} PRIVATE m)
  add_test(NAME emit.jac.${name} COMMAND emit_jac_${name})
endfunction()

# The hand-built model needs no front end.
add_executable(emit_handmodel handmodel.c)
target_compile_options(emit_handmodel PRIVATE ${MEMC_WARNINGS})
target_link_libraries(emit_handmodel PRIVATE memccore)
set(_hand ${CMAKE_CURRENT_BINARY_DIR}/handmodel_emitted.c)
add_custom_command(OUTPUT ${_hand} COMMAND emit_handmodel ${_hand}
                   DEPENDS emit_handmodel VERBATIM)
memc_jac_test(handmodel ${_hand})
# ... its C is golden too (every node kind, the sign helper, a stage) ...
add_test(NAME emit.golden.handmodel
  COMMAND ${CMAKE_COMMAND} -E compare_files ${_hand}
          ${CMAKE_CURRENT_SOURCE_DIR}/handmodel.c.golden)
# ... and its full program links against the runtime
add_executable(emit_handprog ${_hand})
target_compile_options(emit_handprog PRIVATE ${MEMC_WARNINGS})
target_link_libraries(emit_handprog PRIVATE memrt)

# Everything below runs memc on .mem files: it needs the front end.
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/compiler/check.c)
  return()
endif()

# step/window's lowering through the whole front end: accuracy against
# closed forms, no overflow, one exp per step (test_step.c)
add_executable(emit_test_step test_step.c)
target_compile_options(emit_test_step PRIVATE ${MEMC_WARNINGS})
target_link_libraries(emit_test_step PRIVATE memccore)
add_test(NAME emit.step COMMAND emit_test_step)

set(_cmp ${CMAKE_CURRENT_SOURCE_DIR}/compare_emit.cmake)
set(_st ${CMAKE_CURRENT_SOURCE_DIR}/spec_test.cmake)
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/expected.txt _expected
     REGEX "^[^#]")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/expected.txt)
# The harnesses are built once; spec tests compile only the generated C,
# at test time, with these flags (| separated).
foreach(_h jaccheck specsolve fusedsame)
  add_library(emit_${_h} STATIC ${_h}.c)
  target_compile_options(emit_${_h} PRIVATE ${MEMC_WARNINGS})
  target_include_directories(emit_${_h} PRIVATE ${_rtinc})
endforeach()
set(_flags -I${_rtinc})
if(MEMC_SANITIZE)
  list(APPEND _flags ${MEMC_SAN_FLAGS})
endif()
list(JOIN _flags "|" _flags)
get_property(_linklibs GLOBAL PROPERTY MEMC_LINK_LIBS)
list(JOIN _linklibs "|" _linklibs)
set(_regen COMMAND emit_handmodel tests/emit/handmodel.c.golden)
# (tests/compiler/valid holds the front end's valid examples: the
# Jacobians of those are checked here too, for their less common constructs)
file(GLOB _specs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/specs/*.mem
     ${PROJECT_SOURCE_DIR}/tests/specs/*.mem
     ${PROJECT_SOURCE_DIR}/tests/compiler/valid/*.mem
     ${CMAKE_CURRENT_SOURCE_DIR}/*.mem)
foreach(_spec ${_specs})
  get_filename_component(_name ${_spec} NAME_WE)
  file(RELATIVE_PATH _rel ${PROJECT_SOURCE_DIR} ${_spec})
  get_filename_component(_dir ${_rel} DIRECTORY)
  string(REPLACE "/" "_" _tag "${_dir}")
  # spec paths relative to the source root, as the committed files have
  add_test(NAME emit.jac.${_tag}_${_name}
    COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc> -DSPEC=${_rel}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/jac_${_tag}
            -DHARNESS=$<TARGET_FILE:emit_jaccheck>
            -DCC=${CMAKE_C_COMPILER} -DFLAGS=${_flags} -DLIBS=-lm
            -P ${_st}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # known outputs (expected.txt): solve with the spec's settings and compare
  set(_key "${_dir}/${_name}")
  set(_args)
  foreach(_line ${_expected})
    if(_line MATCHES "^${_key} +([A-Za-z_0-9]+) +([^ ]+) +([^ ]+)$")
      list(APPEND _args "${CMAKE_MATCH_1}=${CMAKE_MATCH_2}:${CMAKE_MATCH_3}")
    endif()
  endforeach()
  if(_args)
    list(JOIN _args "|" _args)
    add_test(NAME emit.solve.${_name}
      COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc> -DSPEC=${_rel}
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/solve_${_tag}
              -DHARNESS=$<TARGET_FILE:emit_specsolve>
              -DCC=${CMAKE_C_COMPILER} -DFLAGS=${_flags}
              "-DLIBS=$<TARGET_FILE:memrt>|${_linklibs}" -DARGS=${_args}
              -P ${_st}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  if(_dir STREQUAL "specs")
    add_test(NAME emit.fused.${_name}
      COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc> -DSPEC=${_rel}
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/fused_${_tag}
              -DHARNESS=$<TARGET_FILE:emit_fusedsame>
              -DCC=${CMAKE_C_COMPILER} -DFLAGS=${_flags}
              "-DLIBS=$<TARGET_FILE:memrt>|${_linklibs}" -P ${_st}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    list(APPEND _regen COMMAND memc ${_rel} --emit-c generated/${_name}.c)
    add_test(NAME emit.generated.${_name}
      COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc> -DSPEC=${_rel}
              -DEXPECT=generated/${_name}.c
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/regen_${_name}.c -P ${_cmp}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.c.golden AND
     _dir STREQUAL "tests/emit")
    list(APPEND _regen COMMAND memc ${_rel} --emit-c
                               tests/emit/${_name}.c.golden)
    add_test(NAME emit.golden.${_name}
      COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc> -DSPEC=${_rel}
              -DEXPECT=tests/emit/${_name}.c.golden
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/golden_${_name}.c -P ${_cmp}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endforeach()

# cmake --build build --target memc_regen: rewrite generated/*.c and the
# golden files after an intended emitter change (review the diff!)
add_custom_target(memc_regen ${_regen}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DEPENDS memc VERBATIM)

add_test(NAME emit.cli
  COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc>
          -DCASES=${CMAKE_CURRENT_SOURCE_DIR}/cli_cases.txt
          -DSCRATCH=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli.cmake
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The driver end to end: memc -o builds an executable that runs.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/small.mem)
  add_test(NAME emit.driver
    COMMAND ${CMAKE_COMMAND} -DMEMC=$<TARGET_FILE:memc>
            -DSPEC=${CMAKE_CURRENT_SOURCE_DIR}/small.mem
            -DDIR=${CMAKE_CURRENT_BINARY_DIR}/driver
            "-DEXPECT_REGEX=\n0,1\\.5707963[0-9]*,0\\.5[0-9]*,0\\.5[0-9]*,1"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/driver.cmake)
  add_test(NAME emit.install
    COMMAND ${CMAKE_COMMAND} -DINSTALL_FROM=${PROJECT_BINARY_DIR}
            -DSPEC=${CMAKE_CURRENT_SOURCE_DIR}/small.mem
            -DDIR=${CMAKE_CURRENT_BINARY_DIR}/install
            "-DEXPECT_REGEX=\n0,1\\.5707963[0-9]*,0\\.5[0-9]*,0\\.5[0-9]*,1"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/driver.cmake)
endif()
