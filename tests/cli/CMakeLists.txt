# Command line tests: a hand-written problem with a closed form (linprob.c)
# linked with the real libmemrt, driven by the cases in cases.txt through
# run_case.sh; h5check.c reads the HDF5/CSV output back and compares it
# with the closed form.
add_executable(cli_lin linprob.c)
target_link_libraries(cli_lin PRIVATE memrt)
target_compile_options(cli_lin PRIVATE ${MEMC_WARNINGS})

add_executable(cli_lin_badabi linprob.c)
target_compile_definitions(cli_lin_badabi PRIVATE LIN_ABI=999)
target_link_libraries(cli_lin_badabi PRIVATE memrt)
target_compile_options(cli_lin_badabi PRIVATE ${MEMC_WARNINGS})

add_executable(cli_lin_clash linprob.c)
target_compile_definitions(cli_lin_clash PRIVATE [[LIN_S_OUT="value"]])
target_link_libraries(cli_lin_clash PRIVATE memrt)
target_compile_options(cli_lin_clash PRIVATE ${MEMC_WARNINGS})

add_executable(cli_h5check h5check.c)
target_compile_definitions(cli_h5check PRIVATE _POSIX_C_SOURCE=200809L)
target_include_directories(cli_h5check PRIVATE ${PROJECT_SOURCE_DIR}/runtime/include ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(cli_h5check PRIVATE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES} m)
target_compile_options(cli_h5check PRIVATE ${MEMC_WARNINGS})

set(run ${CMAKE_CURRENT_SOURCE_DIR}/run_case.sh)
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt cli_cases)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS cases.txt)
foreach(line IN LISTS cli_cases)
  if(line MATCHES "^[ \t]*(#|$)")
    continue()
  endif()
  if(NOT line MATCHES "^([^|]*)\\|([^|]*)\\|([^|]*)\\|([^|]*)\\|?(.*)$")
    message(FATAL_ERROR "tests/cli/cases.txt: bad line: ${line}")
  endif()
  string(STRIP "${CMAKE_MATCH_1}" name)
  string(STRIP "${CMAKE_MATCH_2}" want)
  string(STRIP "${CMAKE_MATCH_3}" checks)
  string(STRIP "${CMAKE_MATCH_4}" args)
  string(STRIP "${CMAKE_MATCH_5}" post)
  add_test(NAME cli_${name}
    COMMAND sh ${run} $<TARGET_FILE:cli_lin> $<TARGET_FILE:cli_h5check>
            ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${want}
            "${checks}" "${args}" "${post}")
endforeach()

add_test(NAME cli_abi_mismatch
  COMMAND sh ${run} $<TARGET_FILE:cli_lin_badabi> $<TARGET_FILE:cli_h5check>
          ${CMAKE_CURRENT_BINARY_DIR}/work/abi_mismatch 2
          "stderr~generated for runtime ABI version 999 && nofile=lin.h5"
          "" "")

# An output named "value" would collide with /summary/value: the writer
# refuses before creating anything; the run exits 1 and leaves no file.
add_test(NAME cli_output_name_clash
  COMMAND sh ${run} $<TARGET_FILE:cli_lin_clash> $<TARGET_FILE:cli_h5check>
          ${CMAKE_CURRENT_BINARY_DIR}/work/output_name_clash 1
          "stderr~output name 'value' clashes with && nofile=lin.h5"
          "-q --no-sweep" "")

# The writers on hand-built runs: empty tables, a failed write keeping the
# old file, CSV quoting, the table's stop line, no HDF5 handles left open.
add_executable(cli_writers writers.c)
target_link_libraries(cli_writers PRIVATE memrt)
target_include_directories(cli_writers PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_options(cli_writers PRIVATE ${MEMC_WARNINGS})
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/writers)
add_test(NAME cli_writers COMMAND cli_writers
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/writers)

# The streamed writer (begin/append/finish): h5slab, node data in slabs
# across steps and batches; h5stream, 8 batches of 1..147 steps (forced by
# mrti_h5_set_interval), each file reopened for several batches: after
# every append the file at the path holds exactly the batches written; at
# the end every value and the one-shot file; the one-pass file (no batch
# before the finish) against a batch at every append, value by value
# (h5walk.h), for a sweep, a continuation and an empty run.
add_executable(cli_h5slab h5slab.c)
target_link_libraries(cli_h5slab PRIVATE memrt)
target_include_directories(cli_h5slab PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_options(cli_h5slab PRIVATE ${MEMC_WARNINGS})
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/h5slab)
add_test(NAME cli_h5slab COMMAND cli_h5slab
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/h5slab)
add_executable(cli_h5stream h5stream.c)
target_link_libraries(cli_h5stream PRIVATE memrt ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_include_directories(cli_h5stream PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_options(cli_h5stream PRIVATE ${MEMC_WARNINGS})
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/h5stream)
add_test(NAME cli_h5stream COMMAND cli_h5stream
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work/h5stream)

# Hostile spec paths, doc strings and units (comment ends, line splices,
# trigraphs, %n) compile and run no foreign code; a NUL byte is refused.
add_test(NAME cli_inject
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/inject.sh $<TARGET_FILE:memc>
          ${CMAKE_CURRENT_BINARY_DIR}/work/inject)

# Output safety and interruption: symlinks/FIFOs/hard links refused, modes
# kept, paths checked before the solve, same file under two names, SIGINT/
# SIGTERM/kill -9 mid-sweep and before the first batch read back, file
# size limit, stdout errors.
add_test(NAME cli_safety
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/safety.sh $<TARGET_FILE:cli_lin>
          $<TARGET_FILE:cli_h5check> ${CMAKE_CURRENT_BINARY_DIR}/work/safety)

# memc never overwrites its spec; -o problems are named as such.
add_test(NAME cli_memc_safety
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/memc_safety.sh $<TARGET_FILE:memc>
          ${PROJECT_SOURCE_DIR}/tests/emit/minimal.mem
          ${CMAKE_CURRENT_BINARY_DIR}/work/memc_safety)

# Non-finite constants, a sweep from 1 to 1, step limits, 60,000 lets.
add_test(NAME cli_sema_checks
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sema_checks.sh $<TARGET_FILE:memc>
          ${PROJECT_SOURCE_DIR}/tests/emit/minimal.mem
          ${CMAKE_CURRENT_BINARY_DIR}/work/sema_checks)

# The libFuzzer harnesses (tests/fuzz, only with -DMEMC_FUZZ=ON and clang).
if(MEMC_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fuzz
                   ${CMAKE_BINARY_DIR}/tests/fuzz)
endif()

# two preparation stages: each stage's progress bar names that stage
add_test(NAME cli.stage_bar
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/stage_bar.sh $<TARGET_FILE:memc>
          ${CMAKE_CURRENT_SOURCE_DIR}/stages2.mem ${CMAKE_CURRENT_BINARY_DIR}/stage_bar)
set_tests_properties(cli.stage_bar PROPERTIES LABELS cli)
