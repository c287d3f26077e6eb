// table: samples of x, y, z and yaw at given times (from arrays, or read from a CSV or HDF5
// file by the configuration layer, config/tables.hpp), through the quintic interpolating
// spline with natural ends (models/spline.hpp): positions, rates and accelerations are
// continuous (derivatives up to the fourth), as the controller's second derivative needs.
// Outside the table's times the first or last sample is held at rest.

#include <string>

#include "models/references/registry.hpp"
#include "models/spline.hpp"

namespace quadsim {
namespace {

struct TableReference final : Reference {
  TableReference(InterpolatingSpline x_, InterpolatingSpline y_, InterpolatingSpline z_, InterpolatingSpline yaw_)
      : x(std::move(x_)), y(std::move(y_)), z(std::move(z_)), yaw(std::move(yaw_)) {}
  InterpolatingSpline x, y, z, yaw;
  ReferenceSample sample(double t) const override {
    ReferenceSample r;
    double d[3];
    const auto axis = [&](const InterpolatingSpline& s, AxisReference& a) {
      s.evaluate(t, d);
      a = {d[0], d[1], d[2]};
    };
    axis(x, r.x);
    axis(y, r.y);
    axis(z, r.z);
    axis(yaw, r.psi);
    set_yaw_trig(r);
    return r;
  }
};

}  // namespace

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
    const std::vector<double>& t = p.numbers("t");
    if (t.empty() && !p.text("file").empty())
      throw std::invalid_argument(p.key("file") + " = \"" + p.text("file") +
                                  "\" has not been read (the configuration layer reads it when it loads the "
                                  "configuration: config::read_table_files)");
    if (t.size() < 2)
      throw std::invalid_argument(p.key("t") + ": " + std::to_string(t.size()) +
                                  " samples; expected at least 2 (or " + p.key("file") + ")");
    for (std::size_t i = 1; i < t.size(); ++i)
      if (!(t[i] > t[i - 1]))
        throw std::invalid_argument(p.key("t") + "[" + std::to_string(i) + "] = " + std::to_string(t[i]) +
                                    ": expected strictly increasing times");
    std::vector<double> yaw = p.numbers("yaw");
    if (yaw.empty()) yaw.assign(t.size(), 0.0);
    for (const char* name : {"x", "y", "z"})
      if (p.numbers(name).size() != t.size())
        throw std::invalid_argument(p.key(name) + ": " + std::to_string(p.numbers(name).size()) + " values for " +
                                    std::to_string(t.size()) + " times (" + p.key("t") + ")");
    if (yaw.size() != t.size())
      throw std::invalid_argument(p.key("yaw") + ": " + std::to_string(yaw.size()) + " values for " +
                                  std::to_string(t.size()) + " times (" + p.key("t") + "); or none for 0");
    constexpr int kQuintic = 3;  // minimise the 3rd derivative: degree 5, C^4
    const auto spline = [&](const std::vector<double>& v) {
      return InterpolatingSpline(t, v, kQuintic, InterpolatingSpline::Ends::kNatural);
    };
    return std::make_shared<TableReference>(spline(p.numbers("x")), spline(p.numbers("y")), spline(p.numbers("z")),
                                        spline(yaw));
  };
  return info;
}

}  // namespace quadsim
