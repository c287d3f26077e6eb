# Pure functions over recorded runs: metrics, fits, study summaries. Uses engine types.
quadsim_library(analysis dft.cpp metrics.cpp metric_registry.cpp order_fit.cpp integrator_study.cpp run_summary.cpp chattering_study.cpp)
target_link_libraries(quadsim_analysis PUBLIC quadsim::engine PRIVATE Eigen3::Eigen ${QUADSIM_FMT})
quadsim_install_headers(analysis)
