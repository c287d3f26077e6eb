# The plant, its parameters, actuators, and the scenario components chosen from
# registries (references, disturbances): uses nothing of ours (Eigen for the splines).
quadsim_library(models quadrotor.cpp actuator.cpp spline.cpp
  references/registry.cpp references/helix.cpp references/hover.cpp references/lemniscate.cpp
  references/spline_reference.cpp references/waypoints.cpp references/table.cpp
  disturbances/registry.cpp disturbances/none.cpp disturbances/sinusoid.cpp disturbances/step.cpp
  disturbances/sum_of_sines.cpp disturbances/table.cpp)
target_link_libraries(quadsim_models PRIVATE Eigen3::Eigen)
quadsim_install_headers(models)
