# Front-end tests: one ctest per diagnostics spec in diag/ (its expected
# diagnostics are `# expect:` lines in the spec), one per valid spec in
# valid/ and specs/ (must check without errors or warnings), and the fuzz
# test (10,000 mutated specs through parse + check in one process).
file(GLOB MEMC_DIAG_SPECS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diag/*.mem)
file(GLOB MEMC_VALID_SPECS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/valid/*.mem ${PROJECT_SOURCE_DIR}/specs/*.mem)

if(TARGET memc)
  foreach(spec ${MEMC_DIAG_SPECS} ${MEMC_VALID_SPECS})
    get_filename_component(dir ${spec} DIRECTORY)
    get_filename_component(dir ${dir} NAME)
    get_filename_component(name ${spec} NAME_WE)
    add_test(NAME compiler.${dir}.${name}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_diag.sh
                     $<TARGET_FILE:memc> ${spec})
  endforeach()
endif()

add_executable(memc_fuzz fuzz.c)
target_compile_options(memc_fuzz PRIVATE ${MEMC_WARNINGS})
target_link_libraries(memc_fuzz PRIVATE memccore)
add_test(NAME compiler.fuzz
         COMMAND memc_fuzz -n 10000 ${MEMC_DIAG_SPECS} ${MEMC_VALID_SPECS})
