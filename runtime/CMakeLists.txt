# libmemrt: the collocation BVP runtime every generated program links.
add_library(memrt STATIC
  src/solution.c
  src/colloc.c
  src/solve.c
  src/newton.c
  src/linsol_abd.c
  src/mesh.c
  src/sweep.c
  src/cont.c
  src/arc.c
  src/plan.c
  src/view.c
  src/outputs.c
  src/outfile.c
  src/h5out.c
  src/textout.c
  src/cli.c
)
target_include_directories(memrt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(memrt PRIVATE src ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_options(memrt PRIVATE ${MEMC_WARNINGS})
set_target_properties(memrt PROPERTIES POSITION_INDEPENDENT_CODE ON)

# HDF5, linked statically when the system ships libhdf5.a and it links
# without libcurl and libcrypto: Debian's shared libhdf5 needs both (and
# their ~30 dependencies) for its read-only S3 driver, which libmemrt never
# uses, and loading them was most of a generated program's start-up
# (24 ms of `./pull --help`, docs/performance.md).  The static archive
# pulls in the S3 driver's objects only when they are referenced, so the
# same link line without curl/crypto either links or fails here, at
# configure time.  MEMC_HDF5_STATIC=OFF keeps the shared library.
option(MEMC_HDF5_STATIC "Link HDF5 statically (without curl/crypto) when possible" ON)
set(MEMRT_HDF5_LIBS ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
if(MEMC_HDF5_STATIC)
  set(_h5s)
  set(_ok FALSE)
  foreach(_l ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
    if(_l MATCHES "/libhdf5(_serial)?\\.so$")
      string(REGEX REPLACE "\\.so$" ".a" _a "${_l}")
      if(EXISTS "${_a}")
        list(APPEND _h5s "${_a}")
        set(_ok TRUE)
      else()
        list(APPEND _h5s "${_l}")
      endif()
    elseif(NOT _l MATCHES "(curl|crypto)")
      list(APPEND _h5s "${_l}")
    endif()
  endforeach()
  if(_ok)
    include(CheckCSourceCompiles)
    set(CMAKE_REQUIRED_INCLUDES ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    set(CMAKE_REQUIRED_LIBRARIES ${_h5s})
    check_c_source_compiles([=[
#include <hdf5.h>
int main(void) {
  hid_t f = H5Fcreate("x.h5", H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t p = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_evict_on_close(p, 1);
  return (int)H5Fclose(f) + (int)H5Pclose(p);
}]=] MEMC_HDF5_STATIC_LINKS)
    unset(CMAKE_REQUIRED_INCLUDES)
    unset(CMAKE_REQUIRED_LIBRARIES)
    if(MEMC_HDF5_STATIC_LINKS)
      set(MEMRT_HDF5_LIBS ${_h5s})
      set(_h5a ${_a})
    endif()
  endif()
endif()
# Pre-linked: the runtime's objects and the HDF5 objects they need become
# one relocatable object (ld -r), the only member of libmemrt.a, so that
# linking a generated program does not search and pick through the 12 MB
# HDF5 archive each time (gold: 0.17 s against 0.25 s for tubule,
# docs/performance.md).  Then libhdf5.a is no longer on the link line
# (the libraries it needs, libsz, libz, ..., still are).
if(_h5a AND CMAKE_LINKER AND CMAKE_AR)
  set(_pre ${CMAKE_CURRENT_BINARY_DIR}/memrt_prelinked.o)
  add_custom_command(TARGET memrt POST_BUILD
    COMMAND ${CMAKE_LINKER} -r -o ${_pre} --whole-archive $<TARGET_FILE:memrt>
            --no-whole-archive ${_h5a}
    COMMAND ${CMAKE_COMMAND} -E remove $<TARGET_FILE:memrt>
    COMMAND ${CMAKE_AR} qc $<TARGET_FILE:memrt> ${_pre}
    COMMAND ${CMAKE_RANLIB} $<TARGET_FILE:memrt>
    COMMENT "pre-linking libmemrt.a with the HDF5 objects it uses"
    VERBATIM)
  list(REMOVE_ITEM MEMRT_HDF5_LIBS ${_h5a})
endif()
list(REMOVE_DUPLICATES MEMRT_HDF5_LIBS)

# The libraries after libmemrt.a: SUNDIALS (KINSOL, the KLU linear solver,
# the sparse matrix, the serial vector), KLU itself (memrt calls klu_l_*),
# and what HDF5 needs (libsz, zlib, ...).  Static archives when the system
# ships them and they link (MEMC_STATIC_DEPS, on by default; Debian's
# libsundials-dev, libsuitesparse-dev, libaec-dev and zlib1g-dev have
# them): a generated program then loads only libc and libm, and the 11
# other shared libraries are no longer found, mapped and relocated at
# every start (`./pull --help`: 1.13 -> 0.82 ms, 150 -> 87 page faults;
# issue 10, docs/performance.md).  glibc's libraries (libm, and libdl and
# libpthread, empty archives since glibc 2.34) stay as they are.  The
# sanitizer builds keep the shared libraries by default.  GSL is not
# here: nothing in libmemrt uses it (the runtime tests that do link it).
set(_static_def ON)
if(MEMC_SANITIZE)
  set(_static_def OFF)
endif()
option(MEMC_STATIC_DEPS
  "Link SUNDIALS, KLU, libsz/libaec and zlib statically when their archives exist"
  ${_static_def})
set(_sun kinsol sunlinsolklu sunmatrixsparse nvecserial)
# the headers (SUNDIALS's, and klu.h that sunlinsol_klu.h includes), which
# the archives' paths do not carry as the imported targets do; public, as
# they were through those targets (tests/runtime includes SUNDIALS)
set(MEMRT_SUNDIALS_INCLUDES)
foreach(_t SUNDIALS::kinsol_shared SUNDIALS::KLU)
  if(TARGET ${_t})
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc)
      list(APPEND MEMRT_SUNDIALS_INCLUDES ${_inc})
    endif()
  endif()
endforeach()
target_include_directories(memrt PUBLIC ${MEMRT_SUNDIALS_INCLUDES})
set(_shared_libs)
foreach(_c ${_sun})
  list(APPEND _shared_libs SUNDIALS::${_c}_shared)
endforeach()
find_library(MEMC_KLU_LIBRARY klu)
if(MEMC_KLU_LIBRARY)
  list(APPEND _shared_libs ${MEMC_KLU_LIBRARY})
endif()
list(APPEND _shared_libs ${MEMRT_HDF5_LIBS})
set(MEMRT_LINK_LIBS ${_shared_libs})
set(MEMRT_STATIC_DEPS OFF)
if(MEMC_STATIC_DEPS)
  # path of the archive beside a shared library (libfoo.so[.N...] -> libfoo.a)
  function(_memrt_archive lib out)
    set(${out} "" PARENT_SCOPE)
    if(IS_ABSOLUTE "${lib}" AND lib MATCHES "^(.*/lib[^/]+)\\.so(\\.[0-9.]+)?$")
      if(EXISTS "${CMAKE_MATCH_1}.a")
        set(${out} "${CMAKE_MATCH_1}.a" PARENT_SCOPE)
      endif()
    elseif(IS_ABSOLUTE "${lib}" AND lib MATCHES "\\.a$" AND EXISTS "${lib}")
      set(${out} "${lib}" PARENT_SCOPE)
    endif()
  endfunction()
  set(_st)
  set(_ok TRUE)
  foreach(_c ${_sun})
    set(_a "")
    if(TARGET SUNDIALS::${_c}_static)
      get_target_property(_a SUNDIALS::${_c}_static LOCATION)
    endif()
    if(_a AND EXISTS "${_a}")
      list(APPEND _st "${_a}")
    else()
      set(_ok FALSE)
    endif()
  endforeach()
  # KLU and the SuiteSparse libraries it needs, in link order
  foreach(_n klu amd colamd btf suitesparseconfig)
    find_library(MEMC_${_n}_SO ${_n})
    _memrt_archive("${MEMC_${_n}_SO}" _a)
    if(_a)
      list(APPEND _st "${_a}")
    else()
      set(_ok FALSE)
    endif()
  endforeach()
  # HDF5's dependencies: libsz (libaec's szip interface; libsz.a needs
  # libaec.a) and zlib become archives, everything else (glibc's, and
  # HDF5 itself when it is shared) stays as it is
  foreach(_l ${MEMRT_HDF5_LIBS})
    get_filename_component(_n "${_l}" NAME)
    set(_a "")
    if(_n MATCHES "^lib(sz|z|aec)[.]so")
      _memrt_archive("${_l}" _a)
    endif()
    if(NOT _a)
      list(APPEND _st "${_l}")
      continue()
    endif()
    list(APPEND _st "${_a}")
    if(_n MATCHES "^libsz[.]so")
      find_library(MEMC_aec_SO aec)
      _memrt_archive("${MEMC_aec_SO}" _aec)
      if(_aec)
        list(APPEND _st "${_aec}")
      else()
        set(_ok FALSE)
      endif()
    endif()
  endforeach()
  if(_ok)
    # the whole line must link a program that calls into each of them
    include(CheckCSourceCompiles)
    set(CMAKE_REQUIRED_INCLUDES ${MEMRT_SUNDIALS_INCLUDES})
    set(CMAKE_REQUIRED_LIBRARIES ${_h5a} ${_st} m)
    check_c_source_compiles([=[
#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <szlib.h>
#include <zlib.h>
int main(void) {
  SUNContext ctx;
  if (SUNContext_Create(NULL, &ctx))
    return 1;
  N_Vector y = N_VNew_Serial(4, ctx);
  SUNMatrix A = SUNSparseMatrix(4, 4, 4, CSC_MAT, ctx);
  SUNLinearSolver ls = SUNLinSol_KLU(y, A, ctx);
  void *kin = KINCreate(ctx);
  int r = (int)compressBound(16) + SZ_encoder_enabled();
  KINFree(&kin);
  SUNLinSolFree(ls);
  SUNMatDestroy(A);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  return r == 0;
}]=] MEMC_STATIC_DEPS_LINK)
    unset(CMAKE_REQUIRED_INCLUDES)
    unset(CMAKE_REQUIRED_LIBRARIES)
    if(MEMC_STATIC_DEPS_LINK)
      set(MEMRT_LINK_LIBS ${_st})
      set(MEMRT_STATIC_DEPS ON)
    endif()
  endif()
  if(NOT MEMRT_STATIC_DEPS)
    message(STATUS "memrt: SUNDIALS/KLU/szip/zlib archives missing or not linkable; linking the shared libraries")
  endif()
endif()
list(REMOVE_DUPLICATES MEMRT_LINK_LIBS)
# compiler/ puts the same libraries on a generated program's link line
# (targets there become their files)
set_property(GLOBAL PROPERTY MEMRT_LINK_LIBS "${MEMRT_LINK_LIBS}")
# tests/install checks that programs then load only glibc's libraries
set_property(GLOBAL PROPERTY MEMRT_STATIC_DEPS ${MEMRT_STATIC_DEPS})
target_link_libraries(memrt PUBLIC ${MEMRT_LINK_LIBS} m)

# exported for find_package(memrt) (cmake/export.cmake, included from the
# top level)
install(TARGETS memrt EXPORT memrtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/memrt.h include/memrt_abi.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
