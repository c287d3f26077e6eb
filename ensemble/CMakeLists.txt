# Many runs of one specification (docs/sweeps.md): the sweep's jobs, the pool and the
# writer, what a results file holds of a run. No signal handlers, no exit, no printing of
# its own (through the caller's hooks).
quadsim_library(ensemble sweep_job.cpp runner.cpp progress.cpp run_file.cpp)
target_link_libraries(quadsim_ensemble PUBLIC quadsim::config quadsim::analysis quadsim::engine quadsim::io
  Threads::Threads PRIVATE ${QUADSIM_FMT})
quadsim_install_headers(ensemble)
