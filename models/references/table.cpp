// table: samples of x, y, z and yaw at given times (from arrays, or read from a CSV or HDF5
// file by the configuration layer, config/tables.hpp), through the quintic interpolating
// spline with natural ends (models/spline.hpp): positions, rates and accelerations are
// continuous (derivatives up to the fourth), as the controller's second derivative needs.
// Outside the table's times the first or last sample is held at rest.

#include <string>

#include "quadsim/models/references/registry.hpp"
#include "quadsim/models/references/spline_reference.hpp"
#include "quadsim/models/spline.hpp"

namespace quadsim {

ReferenceInfo table_reference_info() {
  ReferenceInfo info;
  info.name = "table";
  info.doc = "samples of x, y, z, yaw at given times (arrays, or a CSV / HDF5 file), through a quintic spline";
  const std::vector<double> none;
  info.parameters = {
      {"file", "a CSV file with a header row naming the columns t, x, y, z and optionally yaw, or an HDF5 file "
               "(FILE.h5:/dataset, N x 4 or N x 5 in that order); read into the arrays below when the "
               "configuration is loaded",
       std::string()},
      {"t", "sample times, increasing (s)", none},
      {"x", "x at each time (m)", none},
      {"y", "y at each time (m)", none},
      {"z", "z at each time (m)", none},
      {"yaw", "psi_d at each time (rad); empty: 0 throughout", none},
  };
  info.make = [](const Parameters& p) {
    constexpr int kQuintic = 3;  // minimise the 3rd derivative: degree 5, C^4
    return make_spline_reference(p, "t", kQuintic, InterpolatingSpline::Ends::kNatural, "file");
  };
  return info;
}

}  // namespace quadsim
