# cmake -DMEMC=memc -DSPEC=x.mem -DDIR=dir -P driver.cmake
# memc SPEC -o DIR/NAME must build an executable, which must then solve
# the problem: exit status 0 and a CSV summary on stdout.
# With -DINSTALL_FROM=BUILD_DIR, first `cmake --install` that build into
# DIR/prefix and use the installed memc, which must then find the runtime
# in its prefix rather than in the build tree.
file(MAKE_DIRECTORY ${DIR})
if(DEFINED INSTALL_FROM)
  file(REMOVE_RECURSE ${DIR}/prefix)
  execute_process(COMMAND ${CMAKE_COMMAND} --install ${INSTALL_FROM}
                          --prefix ${DIR}/prefix
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cmake --install failed (${rc})")
  endif()
  set(MEMC ${DIR}/prefix/bin/memc)
endif()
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
