#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {

ComponentRegistry<Disturbance>& disturbance_registry() {
  static ComponentRegistry<Disturbance>& registry = *[] {
    auto* r = new ComponentRegistry<Disturbance>;  // never destroyed: runs may outlive static destruction
    for (DisturbanceInfo (*info)() : {none_disturbance_info, sinusoid_disturbance_info, step_disturbance_info,
                                      sum_of_sines_disturbance_info, table_disturbance_info})
      r->add(info());
    return r;
  }();
  return registry;
}

}  // namespace quadsim
