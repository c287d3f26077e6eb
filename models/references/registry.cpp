#include "quadsim/models/references/registry.hpp"

namespace quadsim {

ComponentRegistry<Reference>& reference_registry() {
  static ComponentRegistry<Reference>& registry = *[] {
    auto* r = new ComponentRegistry<Reference>;  // never destroyed: runs may outlive static destruction
    for (ReferenceInfo (*info)() : {helix_reference_info, hover_reference_info, lemniscate_reference_info,
                                    waypoints_reference_info, table_reference_info})
      r->add(info());
    return r;
  }();
  return registry;
}

}  // namespace quadsim
