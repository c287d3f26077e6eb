include(GoogleTest)
# One test executable per tests/test_*.cpp; every TEST becomes a CTest test.
file(GLOB QUADSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${QUADSIM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE quadsim::cli quadsim::ivp_problems GTest::gtest_main ${QUADSIM_FMT})
  target_compile_definitions(${name} PRIVATE QUADSIM_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                           QUADSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
target_include_directories(test_results_file PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_compile_definitions(test_results_file PRIVATE QUADSIM_VERSION="${PROJECT_VERSION}")
add_dependencies(test_results_file quadsim_git_commit)
# Tests that run the binaries.
add_dependencies(test_cli simulate)
add_dependencies(test_integrator_study integrator_study)
add_dependencies(test_chattering_study chattering_study)
add_dependencies(test_binaries paper_reproduction ivp_testset integrator_study chattering_study)
add_dependencies(test_sweep sweep)
add_dependencies(test_writers sweep simulate paper_reproduction integrator_study chattering_study)

# The sweep across MPI ranks, when the sweep binary is built with MPI.
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_executable(sweep_mpi_test sweep_mpi_test.cpp)
  target_link_libraries(sweep_mpi_test PRIVATE quadsim::cli GTest::gtest_main ${QUADSIM_FMT})
  target_compile_definitions(sweep_mpi_test PRIVATE QUADSIM_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    QUADSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADSIM_MPIEXEC="${MPIEXEC_EXECUTABLE}" QUADSIM_MPIEXEC_NUMPROC_FLAG="${MPIEXEC_NUMPROC_FLAG}")
  add_dependencies(sweep_mpi_test sweep)
  # Under AddressSanitizer, no leak reports: Open MPI's components, unloaded at exit,
  # leave allocations whose origin cannot even be named (memory errors still halt).
  set(mpi_test_environment)
  if(QUADSIM_SANITIZE)
    set(mpi_test_environment ENVIRONMENT "ASAN_OPTIONS=halt_on_error=1:detect_leaks=0")
  endif()
  gtest_discover_tests(sweep_mpi_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS mpi ${mpi_test_environment})
endif()
add_dependencies(test_hardening simulate paper_reproduction integrator_study ivp_testset)
target_link_libraries(test_fuzz_regressions PRIVATE quadsim::fuzz_harness)

# Repository checks: the include layering and the document citations.
add_test(NAME Repository.IncludeLayering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME Repository.DocumentCitations
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_citations.py ${PROJECT_SOURCE_DIR})
  add_test(NAME Repository.CitationCheckCatchesViolations
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/check_citations_selftest.py
            ${PROJECT_SOURCE_DIR}/scripts/check_citations.py)
  add_test(NAME Repository.LayeringCheckCatchesViolations
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/check_layering_selftest.py ${CMAKE_COMMAND}
            ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
endif()

# The numpy/scipy peer of the paper scenario (bench/peer/) against simulate: the two models
# agree within the integration tolerances over 2 s, and known model errors are caught.
if(DEFINED Python_EXECUTABLE)
  add_test(NAME Bench.PeerModelAgreement
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/peer_compare.py --check --bin $<TARGET_FILE_DIR:simulate>)
  set_tests_properties(Bench.PeerModelAgreement PROPERTIES TIMEOUT 300)
endif()

# The cluster path under a real Slurm (tests/slurm_test.py on a one-host cluster of
# scripts/slurm_local.sh), with the MPI build of sweep: skipped, with the reason, where
# Slurm cannot start (exit 77). Not under the sanitizers (scripts/sanitize.sh: -LE slurm):
# it checks the deployment, in about 80 s.
if(DEFINED Python_EXECUTABLE AND MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME Slurm.SweepSbatchWithTwoTasksAndATimeLimit
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/slurm_test.py $<TARGET_FILE_DIR:sweep>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_test)
  set_tests_properties(Slurm.SweepSbatchWithTwoTasksAndATimeLimit PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200
                       LABELS slurm)
endif()

# The plot-script lookup of the binaries (experiments/common/plotting.hpp), and simulate --plot.
target_compile_definitions(test_plotting PRIVATE QUADSIM_INSTALLED_SCRIPTS="${QUADSIM_SCRIPTS_FROM_BIN}")
add_dependencies(test_plotting simulate)

# The Python module: every tests/python/test_*.py is one CTest test (pytest, the
# interpreter the module was built for, the module from build/python).
if(QUADSIM_BUILD_PYTHON)
  set(quadsim_pytest ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider)
  set(quadsim_python_env PYTHONPATH=${CMAKE_BINARY_DIR}/python QUADSIM_BIN_DIR=${CMAKE_BINARY_DIR}/bin
                         QUADSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR} MPLBACKEND=Agg)
  file(GLOB QUADSIM_PYTEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(file ${QUADSIM_PYTEST_FILES})
    get_filename_component(name ${file} NAME_WE)
    add_test(NAME Python.${name} COMMAND ${quadsim_pytest} ${file})
    set_tests_properties(Python.${name} PROPERTIES ENVIRONMENT "${quadsim_python_env}" TIMEOUT 300)
  endforeach()
  # Wall-time ratios need the two cores to themselves.
  set_tests_properties(Python.test_threads PROPERTIES RUN_SERIAL TRUE)

  # The documentation: every command block of README.md and docs/*.md runs, in order, in
  # a fresh folder, its output compared where the document shows it (docs/testing.md §2).
  add_test(NAME Docs.RunnerCatchesDrift
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands_selftest.py ${CMAKE_BINARY_DIR})
  file(GLOB QUADSIM_DOCUMENTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
  foreach(doc ${PROJECT_SOURCE_DIR}/README.md ${QUADSIM_DOCUMENTS})
    get_filename_component(name ${doc} NAME_WE)
    add_test(NAME Docs.${name}
      COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py --build ${CMAKE_BINARY_DIR} ${doc})
    set_tests_properties(Docs.${name} PROPERTIES TIMEOUT 600)
  endforeach()
endif()

# The installed package: cmake --install into a prefix inside the build tree (the
# fixture), then an external CMake project built against it, the installed Python
# module imported from the prefix, and an installed binary with the installed scripts.
set(QUADSIM_TEST_PREFIX ${CMAKE_BINARY_DIR}/install-test)
add_test(NAME Install.Tree
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${QUADSIM_TEST_PREFIX}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/install_tree.cmake)
set_tests_properties(Install.Tree PROPERTIES FIXTURES_SETUP quadsim_installed)
add_test(NAME Install.ConsumerProject
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DPREFIX=${QUADSIM_TEST_PREFIX}
          -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer-test -DSIMULATE=$<TARGET_FILE:simulate> "-DSANITIZE=${QUADSIM_SANITIZE}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(Install.ConsumerProject PROPERTIES FIXTURES_REQUIRED quadsim_installed TIMEOUT 300)
if(QUADSIM_BUILD_PYTHON)
  foreach(case installed_tree_layout installed_module_imports_outside_the_build_tree
               installed_binary_draws_with_the_installed_scripts
               installed_module_plots_with_the_installed_scripts)
    add_test(NAME Install.${case}
      COMMAND ${quadsim_pytest} ${CMAKE_CURRENT_SOURCE_DIR}/python/install/test_installed.py::test_${case})
    set_tests_properties(Install.${case} PROPERTIES FIXTURES_REQUIRED quadsim_installed TIMEOUT 300
                         ENVIRONMENT "${quadsim_python_env};QUADSIM_INSTALL_PREFIX=${QUADSIM_TEST_PREFIX}")
  endforeach()
endif()
