# libmemshell: the Kirchhoff-Love shell runtime (issue 12, docs/shell.md),
# beside libmemrt.  It needs PETSc (Debian: libpetsc-real-dev, 3.18, with
# MUMPS) and MPI; configure stops with a message when they are missing.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC IMPORTED_TARGET PETSc)
if(NOT PETSC_FOUND)
  message(FATAL_ERROR
    "PETSc not found (pkg-config module PETSc): libmemshell, the shell "
    "runtime, needs it.  On Debian 12: apt-get install libpetsc-real-dev "
    "(scripts/setup.sh installs it), or set PKG_CONFIG_PATH to a PETSc "
    "build's lib/pkgconfig.")
endif()
find_package(MPI REQUIRED COMPONENTS C)
add_library(memshell STATIC patch.c solve.c output.c)
target_include_directories(memshell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(memshell PRIVATE ${MEMC_WARNINGS})
target_link_libraries(memshell PUBLIC PkgConfig::PETSC MPI::MPI_C m)
