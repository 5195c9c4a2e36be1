# memc, the compiler.  memccore holds every pass (static library shared by
# the driver and the unit tests in tests/compiler and tests/emit); memc is
# the driver (main.c).  memc_config.h tells the driver where the runtime
# is in this build tree and the full link line of a generated program.
set(MEMC_GEN_SRCS)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/lex.l AND
   EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/parse.y)
  BISON_TARGET(memc_parser parse.y ${CMAKE_CURRENT_BINARY_DIR}/parse.tab.c
               DEFINES_FILE ${CMAKE_CURRENT_BINARY_DIR}/parse.tab.h)
  FLEX_TARGET(memc_lexer lex.l ${CMAKE_CURRENT_BINARY_DIR}/lex.yy.c)
  set(MEMC_GEN_SRCS ${BISON_memc_parser_OUTPUTS} ${FLEX_memc_lexer_OUTPUTS})
  # flex/bison skeleton code is not ours to fix; keep -Werror for our code
  set_source_files_properties(${MEMC_GEN_SRCS} PROPERTIES COMPILE_OPTIONS
    "-Wno-unused-function;-Wno-sign-compare;-Wno-unused-parameter;-Wno-missing-prototypes;-Wno-shadow")
endif()

file(GLOB MEMC_CORE_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM MEMC_CORE_SRCS ${CMAKE_CURRENT_SOURCE_DIR}/main.c)
add_library(memccore STATIC ${MEMC_CORE_SRCS} ${MEMC_GEN_SRCS})
target_include_directories(memccore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                           ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(memccore PRIVATE ${MEMC_WARNINGS})
target_link_libraries(memccore PUBLIC m)

# ---- the link line of a generated program, as C string literals: the
# libraries libmemrt links (runtime/CMakeLists.txt: SUNDIALS, KLU, libsz,
# zlib as static archives when possible, HDF5 already inside libmemrt.a)
get_property(_rtlibs GLOBAL PROPERTY MEMRT_LINK_LIBS)
set(_libs)
foreach(_l ${_rtlibs})
  if(TARGET ${_l})
    list(APPEND _libs "$<TARGET_FILE:${_l}>")
  elseif(IS_ABSOLUTE ${_l} OR _l MATCHES "^-")
    list(APPEND _libs ${_l})
  else()
    list(APPEND _libs "-l${_l}")
  endif()
endforeach()
list(APPEND _libs -lm)
list(REMOVE_DUPLICATES _libs)
# tests/emit links its generated-code tests the same way
set_property(GLOBAL PROPERTY MEMC_LINK_LIBS "${_libs}")
list(JOIN _libs "\", \"" _libs_c)
set(MEMC_LINK_LIBS_C "\"${_libs_c}\"")
set(MEMC_EXTRA_FLAGS_C "")
if(MEMC_SANITIZE)
  list(JOIN MEMC_SAN_FLAGS "\", \"" _san_c)
  set(MEMC_EXTRA_FLAGS_C "\"${_san_c}\", ")
endif()
configure_file(memc_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/memc_config.h.gen
               @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/memc_config.h
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/memc_config.h.gen)

add_executable(memc main.c)
target_compile_options(memc PRIVATE ${MEMC_WARNINGS})
# memc compiles the C it generates with -Werror only in a CI/test build
# (MEMC_WERROR=ON); an installed memc must not fail on a newer compiler's
# new warning.
if(MEMC_WERROR)
  target_compile_definitions(memc PRIVATE MEMC_CC_WERROR=1)
endif()
target_link_libraries(memc PRIVATE memccore)
# generated programs link libmemrt, so it must exist before memc is used
add_dependencies(memc memrt)
install(TARGETS memc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
