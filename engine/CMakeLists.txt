# Scenario, validation, the closed loop, event mode and simulate(): uses models,
# controllers and integrators.
quadsim_library(engine scenario.cpp scenario_keys.cpp closed_loop.cpp closed_loop_jacobian.cpp simulation.cpp step_check.cpp
  envelope.cpp sweep/random.cpp sweep/sweep_spec.cpp
  simulator.cpp switched/switched_system.cpp switched/filippov.cpp switched/second_order.cpp switched/moded_system.cpp switched/event_driver.cpp
  sampled/sample_driver.cpp)
target_link_libraries(quadsim_engine PUBLIC quadsim::models quadsim::controllers quadsim::integrators
  PRIVATE Eigen3::Eigen Boost::headers ${QUADSIM_FMT})
quadsim_install_headers(engine)
