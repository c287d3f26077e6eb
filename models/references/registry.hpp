#pragma once
// The built-in references, one file each (docs/extending.md §2): the entries of
// reference_registry().

#include "quadsim/models/reference.hpp"

namespace quadsim {

ReferenceInfo helix_reference_info();       // models/references/helix.cpp
ReferenceInfo hover_reference_info();       // models/references/hover.cpp
ReferenceInfo lemniscate_reference_info();  // models/references/lemniscate.cpp
ReferenceInfo waypoints_reference_info();   // models/references/waypoints.cpp
ReferenceInfo table_reference_info();       // models/references/table.cpp

}  // namespace quadsim
