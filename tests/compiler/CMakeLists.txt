# Front-end tests, all data:
#   diag/*.mem   one spec per diagnostic; the expected messages are
#                `# expect:` lines in the spec (run_diag.sh)
#   valid/*.mem  and the shipped specs/*.mem must check with no error and
#                no warning (run_diag.sh with no expectations)
#   dump/*.mem   golden `memc --dump=model` output in dump/NAME.model
#   fuzz         10,000 mutants of all of these through parse + check in
#                one process (memc_fuzz)
file(GLOB MEMC_DIAG_SPECS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diag/*.mem)
file(GLOB MEMC_VALID_SPECS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/valid/*.mem ${PROJECT_SOURCE_DIR}/specs/*.mem)
file(GLOB MEMC_DUMP_SPECS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dump/*.mem)

if(TARGET memc)
  foreach(spec ${MEMC_DIAG_SPECS} ${MEMC_VALID_SPECS})
    get_filename_component(dir ${spec} DIRECTORY)
    get_filename_component(dir ${dir} NAME)
    get_filename_component(name ${spec} NAME_WE)
    add_test(NAME compiler.${dir}.${name}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_diag.sh
                     $<TARGET_FILE:memc> ${spec})
  endforeach()
  foreach(spec ${MEMC_DUMP_SPECS})
    get_filename_component(name ${spec} NAME_WE)
    get_filename_component(dir ${spec} DIRECTORY)
    add_test(NAME compiler.dump.${name}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_dump.sh
                     $<TARGET_FILE:memc> ${spec} ${dir}/${name}.model)
  endforeach()
endif()

add_executable(memc_fuzz fuzz.c)
target_compile_options(memc_fuzz PRIVATE ${MEMC_WARNINGS})
target_link_libraries(memc_fuzz PRIVATE memccore)
add_test(NAME compiler.fuzz
         COMMAND memc_fuzz -n 10000 ${MEMC_DIAG_SPECS} ${MEMC_VALID_SPECS}
                 ${MEMC_DUMP_SPECS})
# the harness itself: a crash in the middle of a run must fail it
add_test(NAME compiler.fuzz_selftest
         COMMAND memc_fuzz -n 1000 -c 777 ${MEMC_VALID_SPECS})
set_tests_properties(compiler.fuzz_selftest PROPERTIES WILL_FAIL TRUE)
