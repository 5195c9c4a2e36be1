# libFuzzer harnesses (clang, -DMEMC_FUZZ=ON): the compiler pipeline and
# the runtime's command line.  tests/fuzz/run.sh configures, builds and
# runs them; see README.md.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MEMC_FUZZ=ON needs clang (CC=clang)")
endif()
add_executable(fuzz_compiler ${CMAKE_CURRENT_LIST_DIR}/fuzz_compiler.c)
target_link_libraries(fuzz_compiler PRIVATE memccore)
target_link_options(fuzz_compiler PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_cli ${CMAKE_CURRENT_LIST_DIR}/fuzz_cli.c)
target_link_libraries(fuzz_cli PRIVATE memrt)
target_link_options(fuzz_cli PRIVATE -fsanitize=fuzzer)
