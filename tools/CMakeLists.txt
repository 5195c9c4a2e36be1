# memplot (tools/memplot/memplot): pictures and ParaView surfaces of a memc
# HDF5 file, installed next to memc.  It runs on the Python 3 that has
# h5py, numpy and matplotlib (Debian: python3-h5py, python3-numpy,
# python3-matplotlib; scripts/setup.sh installs them): the system
# interpreter /usr/bin/python3 first, since a python3 earlier on PATH (a
# pyenv or a virtualenv) need not have Debian's packages.  The build copy
# build/tools/memplot and the installed one start with that interpreter.
set(MEMPLOT_PYTHON "" CACHE FILEPATH
    "Python 3 interpreter for memplot (empty: find one with h5py, numpy, matplotlib)")
if(NOT MEMPLOT_PYTHON)
  set(_cands /usr/bin/python3)
  find_program(_memplot_py_path NAMES python3 NO_CACHE)
  if(_memplot_py_path)
    list(APPEND _cands ${_memplot_py_path})
  endif()
  foreach(_py ${_cands})
    if(EXISTS ${_py})
      execute_process(COMMAND ${_py} -c "import h5py, numpy, matplotlib"
                      RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(MEMPLOT_PYTHON ${_py})
        break()
      endif()
    endif()
  endforeach()
  if(NOT MEMPLOT_PYTHON)
    list(GET _cands 0 _first)
    set(MEMPLOT_PYTHON ${_first})
    message(WARNING "memplot: no Python 3 with h5py, numpy and matplotlib "
            "found (apt-get install python3-h5py python3-numpy "
            "python3-matplotlib, or bash scripts/setup.sh); memplot will "
            "say so when run, and its tests fail")
  endif()
endif()
set(MEMPLOT_PYTHON ${MEMPLOT_PYTHON} PARENT_SCOPE)
message(STATUS "memplot: Python ${MEMPLOT_PYTHON}")

# the script with its first line replaced by the chosen interpreter
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/memplot/memplot _src)
string(REGEX REPLACE "^#![^\n]*\n" "#!${MEMPLOT_PYTHON}\n" _src "${_src}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/memplot.gen "${_src}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/memplot/memplot)
file(COPY ${CMAKE_CURRENT_BINARY_DIR}/memplot.gen
     DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/tmp
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
                      GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
file(RENAME ${CMAKE_CURRENT_BINARY_DIR}/tmp/memplot.gen
     ${CMAKE_CURRENT_BINARY_DIR}/memplot)
install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/memplot
        DESTINATION ${CMAKE_INSTALL_BINDIR})
