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
  src/outputs.c
  src/h5out.c
  src/cli.c
)
target_include_directories(memrt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(memrt PRIVATE src ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_options(memrt PRIVATE ${MEMC_WARNINGS})
set_target_properties(memrt PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(memrt PUBLIC
  SUNDIALS::kinsol_shared SUNDIALS::sunlinsolklu_shared
  SUNDIALS::sunmatrixsparse_shared SUNDIALS::nvecserial_shared
  ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES} GSL::gsl m)

# exported for find_package(memrt) (cmake/export.cmake, included from the
# top level)
install(TARGETS memrt EXPORT memrtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/memrt.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
