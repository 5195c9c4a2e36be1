# memc: compiler (compiler/) + collocation runtime (runtime/) for membrane
# shape BVPs.  One configure builds both, the shipped generated programs and
# the test suite.  MEMC_SANITIZE=ON builds everything with ASan+UBSan.
cmake_minimum_required(VERSION 3.18)
project(memc VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

set(MEMC_WARNINGS -Wall -Wextra -Wshadow -Wmissing-prototypes)
option(MEMC_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# -Werror is for CI and the test suite only (scripts/test.sh passes
# -DMEMC_WERROR=ON): a user's build, in any build type and with any newer
# compiler, must never fail on a warning (issue 8, gcc 12's
# -Wstringop-overflow at -O3).
option(MEMC_WERROR "Treat warnings as errors (CI; off for users)" OFF)
if(MEMC_WERROR)
  list(APPEND MEMC_WARNINGS -Werror)
endif()
# MEMC_FUZZ=ON (with CC=clang): everything is built for libFuzzer's
# coverage (-fsanitize=fuzzer-no-link, plus ASan+UBSan) and tests/fuzz
# adds the harnesses; tests/fuzz/run.sh does all of it.
option(MEMC_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
if(MEMC_FUZZ)
  set(MEMC_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(MEMC_SANITIZE)
  set(MEMC_SAN_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
                     -fno-sanitize-recover=undefined)
  add_compile_options(${MEMC_SAN_FLAGS})
  add_link_options(${MEMC_SAN_FLAGS})
endif()

find_package(SUNDIALS REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GSL REQUIRED)
find_package(FLEX REQUIRED)
find_package(BISON 3.0 REQUIRED)

include(GNUInstallDirs)
enable_testing()

add_subdirectory(runtime)
# libmemshell, the shell runtime (PETSc + MPI; issue 12)
add_subdirectory(shell)
add_subdirectory(compiler)
# `memc -o` links shell programs against libmemshell (compiler/shell_emit.c)
add_dependencies(memc memshell)
# memplot (installed with memc; its install rule) -- before tests/, which
# run it with the interpreter tools/ chose
add_subdirectory(tools)
# libmemrt for other projects: CMake package + pkg-config (install rules)
include(runtime/cmake/export.cmake)
add_subdirectory(tests)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
