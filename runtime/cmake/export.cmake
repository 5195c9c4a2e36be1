# Install/export rules of libmemrt for other projects (issue 11): a CMake
# package (find_package(memrt), imported target memrt::memrt) and a
# pkg-config file (memrt.pc).  Included by the top-level CMakeLists.txt
# after compiler/, whose MEMC_LINK_LIBS (the link line of a generated
# program) is also the link line of the pkg-config file.
include(CMakePackageConfigHelpers)
set(MEMRT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/memrt)
file(STRINGS ${PROJECT_SOURCE_DIR}/runtime/include/memrt_abi.h _abi
     REGEX "^#define MRT_ABI_VERSION[ \t]+[0-9]+")
string(REGEX REPLACE ".*MRT_ABI_VERSION[ \t]+([0-9]+).*" "\\1" MEMRT_ABI_VERSION "${_abi}")

install(EXPORT memrtTargets NAMESPACE memrt:: DESTINATION ${MEMRT_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/memrtConfig.cmake.in
  ${PROJECT_BINARY_DIR}/runtime/memrtConfig.cmake
  INSTALL_DESTINATION ${MEMRT_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/runtime/memrtConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/runtime/memrtConfig.cmake
              ${PROJECT_BINARY_DIR}/runtime/memrtConfigVersion.cmake
        DESTINATION ${MEMRT_CMAKE_DIR})

# pkg-config: the libraries as the generated programs link them (absolute
# paths of the SUNDIALS/KLU/libsz/zlib archives, or of the shared
# libraries without MEMC_STATIC_DEPS; -lm)
get_property(_libs GLOBAL PROPERTY MEMC_LINK_LIBS)
list(JOIN _libs " " MEMRT_PC_LIBS)
# relocatable: the prefix is found from the .pc file's own place, so
# `cmake --install build --prefix DIR` gives a working file in DIR
file(RELATIVE_PATH MEMRT_PC_UP /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" MEMRT_PC_UP "${MEMRT_PC_UP}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/memrt.pc.in
               ${PROJECT_BINARY_DIR}/runtime/memrt.pc.gen @ONLY)
file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/runtime/memrt.pc
     INPUT ${PROJECT_BINARY_DIR}/runtime/memrt.pc.gen)
install(FILES ${PROJECT_BINARY_DIR}/runtime/memrt.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
