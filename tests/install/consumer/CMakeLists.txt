# A project outside memc's tree: a hand-written problem against the ABI
# (tests/cli/linprob.c, passed in as LINPROB) linked in one line against an
# installed libmemrt.
cmake_minimum_required(VERSION 3.18)
project(memrt_consumer LANGUAGES C)
find_package(memrt 0.1 REQUIRED)
message(STATUS "memrt ${memrt_VERSION} (ABI ${memrt_ABI_VERSION}) from ${memrt_DIR}")
add_executable(linprob ${LINPROB})
target_link_libraries(linprob PRIVATE memrt::memrt)
