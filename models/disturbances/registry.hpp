#pragma once
// The built-in disturbances, one file each (docs/extending.md §3): the entries of
// disturbance_registry().

#include "quadsim/models/disturbance.hpp"

namespace quadsim {

DisturbanceInfo none_disturbance_info();          // models/disturbances/none.cpp
DisturbanceInfo sinusoid_disturbance_info();      // models/disturbances/sinusoid.cpp
DisturbanceInfo step_disturbance_info();          // models/disturbances/step.cpp
DisturbanceInfo sum_of_sines_disturbance_info();  // models/disturbances/sum_of_sines.cpp
DisturbanceInfo table_disturbance_info();         // models/disturbances/table.cpp

}  // namespace quadsim
