# cmake -DMEMC=memc -DSPEC=rel/path.mem -DOUT=dir -DHARNESS=lib.a
#       -DCC=cc -DFLAGS=a|b -DLIBS=a|b [-DARGS=a|b] -P spec_test.cmake
# (from the source root).  Emits SPEC's C with memc, compiles it with
# -DMEMC_NO_MAIN, links it with HARNESS (jaccheck.c or specsolve.c, built
# as a static library that holds main) with the same
# warnings as memc uses, and runs the result with ARGS.  Done at test time,
# not build time, so a broken spec fails its own tests, not the build.
get_filename_component(name ${SPEC} NAME_WE)
file(MAKE_DIRECTORY ${OUT})
set(c ${OUT}/${name}.c)
set(exe ${OUT}/${name})
execute_process(COMMAND ${MEMC} ${SPEC} --emit-c ${c} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "memc ${SPEC} failed (${rc})")
endif()
string(REPLACE "|" ";" flags "${FLAGS}")
string(REPLACE "|" ";" libs "${LIBS}")
string(REPLACE "|" ";" args "${ARGS}")
execute_process(
  COMMAND ${CC} -std=c11 -O2 -Wall -Wextra -Wshadow -Wmissing-prototypes
          -Werror ${flags} -DMEMC_NO_MAIN ${c} ${HARNESS} -o ${exe} ${libs}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compiling the C memc emitted for ${SPEC} failed")
endif()
execute_process(COMMAND ${exe} ${args} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${name}: exit status ${rc}")
endif()
