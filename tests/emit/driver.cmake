# cmake -DMEMC=memc -DSPEC=x.mem -DDIR=dir -P driver.cmake
# memc SPEC -o DIR/NAME must build an executable, which must then solve
# the problem: exit status 0 and a CSV summary on stdout.
file(MAKE_DIRECTORY ${DIR})
get_filename_component(name ${SPEC} NAME_WE)
file(REMOVE ${DIR}/${name})
execute_process(COMMAND ${MEMC} ${SPEC} -o ${DIR}/${name} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT EXISTS ${DIR}/${name})
  message(FATAL_ERROR "memc ${SPEC} -o ${DIR}/${name} failed (${rc})")
endif()
execute_process(COMMAND ${DIR}/${name} --quiet --no-h5 --csv -
                WORKING_DIRECTORY ${DIR}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${DIR}/${name} exited with ${rc}")
endif()
if(DEFINED EXPECT_REGEX AND NOT out MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "output does not match ${EXPECT_REGEX}")
endif()
