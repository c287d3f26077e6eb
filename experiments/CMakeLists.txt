# Experiment binaries: thin mains over the engine (built to build/bin/).

# What the binaries share: reporting, plotting, exit codes, their common options.
quadsim_library(cli common/options.cpp common/reporting.cpp common/plotting.cpp common/interrupts.cpp common/progress.cpp
  common/allocator.cpp)
target_link_libraries(quadsim_cli PUBLIC quadsim::ensemble quadsim::config quadsim::engine quadsim::io quadsim::analysis CLI11::CLI11
  PRIVATE ${QUADSIM_FMT})
# Binaries find their plot scripts beside them (PREFIX/bin -> PREFIX/share/quadsim/scripts),
# or in $QUADSIM_SCRIPTS; never in the source tree they were built from, which may have
# moved or changed since (experiments/common/plotting.hpp). The build tree has the same
# layout: the scripts are copied to build/share/quadsim/scripts at build time, so that an
# edited script is used after the next build of any binary.
target_compile_definitions(quadsim_cli PRIVATE QUADSIM_INSTALLED_SCRIPTS="${QUADSIM_SCRIPTS_FROM_BIN}")
file(GLOB QUADSIM_PLOT_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot_*.py)
get_filename_component(QUADSIM_BUILD_SCRIPTS_DIR ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${QUADSIM_SCRIPTS_FROM_BIN} ABSOLUTE)
set(QUADSIM_BUILD_SCRIPTS)
foreach(script ${QUADSIM_PLOT_SCRIPTS})
  get_filename_component(name ${script} NAME)
  add_custom_command(OUTPUT ${QUADSIM_BUILD_SCRIPTS_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${script} ${QUADSIM_BUILD_SCRIPTS_DIR}/${name}
    DEPENDS ${script} COMMENT "Copying ${name} beside the binaries" VERBATIM)
  list(APPEND QUADSIM_BUILD_SCRIPTS ${QUADSIM_BUILD_SCRIPTS_DIR}/${name})
endforeach()
add_custom_target(quadsim_plot_scripts ALL DEPENDS ${QUADSIM_BUILD_SCRIPTS})
add_dependencies(quadsim_cli quadsim_plot_scripts)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/common/ DESTINATION ${QUADSIM_INSTALL_INCLUDEDIR}/experiments/common
        FILES_MATCHING PATTERN "*.hpp")

foreach(binary simulate paper_reproduction integrator_study chattering_study)
  add_executable(${binary} ${binary}.cpp)
  target_link_libraries(${binary} PRIVATE quadsim::cli ${QUADSIM_FMT})
  quadsim_program(${binary})
endforeach()

add_executable(ivp_testset ivp_testset.cpp)
target_link_libraries(ivp_testset PRIVATE quadsim::cli quadsim::ivp_problems ${QUADSIM_FMT})
quadsim_program(ivp_testset)
# chattering_study runs its cells on a pool of threads.
target_link_libraries(chattering_study PRIVATE Threads::Threads)

# sweep: the runner is the ensemble library's (ensemble/); the binary adds its signals and MPI.
add_executable(sweep sweep.cpp)
target_link_libraries(sweep PRIVATE quadsim::cli ${QUADSIM_FMT})
# Across ranks when MPI is there (Debian: libopenmpi-dev, openmpi-bin).
if(MPI_CXX_FOUND)
  target_sources(sweep PRIVATE sweep/mpi_workers.cpp)
  target_link_libraries(sweep PRIVATE MPI::MPI_CXX)
  target_compile_definitions(sweep PRIVATE QUADSIM_WITH_MPI)
else()
  quadsim_program(sweep)  # with MPI it loads Open MPI's C++ library, and libstdc++ with it
endif()

install(TARGETS simulate paper_reproduction integrator_study chattering_study ivp_testset sweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/configs/ DESTINATION ${QUADSIM_INSTALL_DATADIR}/configs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${QUADSIM_INSTALL_DATADIR}/scripts
        FILES_MATCHING PATTERN "plot_*.py")
