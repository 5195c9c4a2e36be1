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
# compiler/ puts the same libraries on a generated program's link line
set_property(GLOBAL PROPERTY MEMRT_HDF5_LIBS "${MEMRT_HDF5_LIBS}")
target_link_libraries(memrt PUBLIC
  SUNDIALS::kinsol_shared SUNDIALS::sunlinsolklu_shared
  SUNDIALS::sunmatrixsparse_shared SUNDIALS::nvecserial_shared
  ${MEMRT_HDF5_LIBS} GSL::gsl m)

# exported for find_package(memrt) (cmake/export.cmake, included from the
# top level)
install(TARGETS memrt EXPORT memrtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/memrt.h include/memrt_abi.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
