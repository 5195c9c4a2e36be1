# cmake -DMEMC=memc -DCASES=cli_cases.txt -DSCRATCH=dir -P cli.cmake
# (from the source root)
# Runs every case of CASES and fails if any exit status or message differs.
file(STRINGS ${CASES} lines REGEX "^[0-9]")
set(bad 0)
foreach(line IN LISTS lines)
  string(REGEX MATCH "^([0-9]+)\\|([^|]*)\\|(.*)$" _ "${line}")
  set(want_rc ${CMAKE_MATCH_1})
  set(regex "${CMAKE_MATCH_2}")
  set(argtext "${CMAKE_MATCH_3}")
  separate_arguments(args UNIX_COMMAND "${argtext}")
  # leading NAME=VALUE words are environment settings; TMPDIR is always
  # the scratch directory, so kept temporaries do not litter /tmp
  set(envs TMPDIR=${SCRATCH})
  while(args MATCHES "^[A-Z_]+=")
    list(POP_FRONT args e)
    list(APPEND envs ${e})
  endwhile()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env ${envs} ${MEMC} ${args}
                  RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc STREQUAL want_rc OR NOT "${out}${err}" MATCHES "${regex}")
    message("FAIL: memc ${argtext}: exit ${rc} (want ${want_rc}), "
            "output must match '${regex}':\n${out}${err}")
    math(EXPR bad "${bad} + 1")
  endif()
endforeach()
list(LENGTH lines n)
message("${n} cases, ${bad} failed")
if(bad)
  message(FATAL_ERROR "memc command-line cases failed")
endif()
