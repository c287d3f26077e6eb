# The Python module quadsim (pybind11): a thin layer over the engine, io, analysis and
# the configuration code the binaries use (experiments/common), so that Python gets the
# same keys, messages and results files. Built to build/python/ (PYTHONPATH=build/python)
# with its type stubs beside it.
# NO_EXTRAS: no link-time optimisation (of one file over libraries built without it).
pybind11_add_module(quadsim_python MODULE NO_EXTRAS quadsim_module.cpp)
set_target_properties(quadsim_python PROPERTIES OUTPUT_NAME quadsim LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(quadsim_python PRIVATE quadsim::ensemble ${QUADSIM_FMT})
target_compile_definitions(quadsim_python PRIVATE QUADSIM_VERSION="${PROJECT_VERSION}")
# The static libraries' symbols stay inside the module.
target_link_options(quadsim_python PRIVATE -Wl,--exclude-libs,ALL)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/quadsim.pyi
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/quadsim.pyi ${CMAKE_BINARY_DIR}/python/quadsim.pyi
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/quadsim.pyi
  COMMENT "Copying the quadsim type stubs")
add_custom_target(quadsim_python_stubs ALL DEPENDS ${CMAKE_BINARY_DIR}/python/quadsim.pyi)

# Installed where the chosen interpreter looks for packages of the prefix: for Debian's
# python3 and the prefix /usr/local, /usr/local/lib/python3.11/dist-packages.
set(QUADSIM_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages
    CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
# quadsim.plot finds scripts/plot_run.py beside the module as the binaries find theirs:
# installed, PREFIX/share/quadsim/scripts relative to the module's folder; in the build
# tree, the copies experiments/CMakeLists.txt makes in build/share/quadsim/scripts.
file(RELATIVE_PATH QUADSIM_SCRIPTS_FROM_MODULE /${QUADSIM_PYTHON_INSTALL_DIR} /${QUADSIM_INSTALL_DATADIR}/scripts)
target_compile_definitions(quadsim_python PRIVATE QUADSIM_SCRIPTS_FROM_MODULE="${QUADSIM_SCRIPTS_FROM_MODULE}")
add_dependencies(quadsim_python quadsim_plot_scripts)
install(TARGETS quadsim_python LIBRARY DESTINATION ${QUADSIM_PYTHON_INSTALL_DIR})
install(FILES quadsim.pyi DESTINATION ${QUADSIM_PYTHON_INSTALL_DIR})
