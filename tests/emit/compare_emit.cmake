# cmake -DMEMC=memc -DSPEC=x.mem -DEXPECT=file -DOUT=tmp -P compare_emit.cmake
# Emits SPEC's C into OUT and fails unless it equals EXPECT byte for byte.
execute_process(COMMAND ${MEMC} ${SPEC} --emit-c ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "memc ${SPEC} failed (${rc})")
endif()
if(NOT EXISTS ${EXPECT})
  message(FATAL_ERROR "${EXPECT} is missing; create it with\n"
          "  memc ${SPEC} --emit-c ${EXPECT}   (from the source root)")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${EXPECT}
                RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  execute_process(COMMAND diff -u ${EXPECT} ${OUT})
  message(FATAL_ERROR "${EXPECT} differs from what memc emits now; if the "
          "change is intended, regenerate it with\n"
          "  memc ${SPEC} --emit-c ${EXPECT}   (from the source root)")
endif()
