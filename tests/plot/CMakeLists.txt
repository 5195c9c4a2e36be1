# memplot (tools/memplot): the plotted data must equal the file's data
# (read back from the figures' artists and compared with h5py), every image
# has the expected pixel size, bad input gets a clear error; --vtk read back
# with VTK (python3-vtk9) and rendered offscreen under xvfb-run; the h5py
# examples of docs/output.md run.  No golden images.  The packages come from
# scripts/setup.sh (python3-h5py python3-numpy python3-matplotlib
# python3-vtk9 xvfb xauth libgl1-mesa-dri vim); a missing one fails the test
# with its name.
set(PLOT_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
set(MEMPLOT ${PROJECT_BINARY_DIR}/tools/memplot)

add_test(NAME plot.data
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_data.sh $<TARGET_FILE:memc>
          ${PROJECT_SOURCE_DIR}/specs ${PLOT_DATA} $<TARGET_FILE:cli_lin>)
set_tests_properties(plot.data PROPERTIES FIXTURES_SETUP plot_data
                     TIMEOUT 300 LABELS nosan)

add_test(NAME plot.memplot
  COMMAND ${MEMPLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_memplot.py
          ${MEMPLOT} ${PLOT_DATA} ${CMAKE_CURRENT_BINARY_DIR}/memplot)
add_test(NAME plot.vtk
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_vtk.sh ${MEMPLOT_PYTHON}
          ${CMAKE_CURRENT_SOURCE_DIR}/test_vtk.py
          ${MEMPLOT} ${PLOT_DATA} ${CMAKE_CURRENT_BINARY_DIR}/vtk)
add_test(NAME plot.docs
  COMMAND ${MEMPLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_docs.py
          ${PROJECT_SOURCE_DIR}/docs/output.md ${PLOT_DATA}
          ${CMAKE_CURRENT_BINARY_DIR}/docs)
set_tests_properties(plot.memplot plot.vtk plot.docs PROPERTIES
  FIXTURES_REQUIRED plot_data TIMEOUT 600 LABELS nosan)

# editors/: vim syntax and TextMate grammar against the lexer's keywords and
# the compiler's built-ins
add_test(NAME plot.editors
  COMMAND ${MEMPLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_editors.py ${PROJECT_SOURCE_DIR})
