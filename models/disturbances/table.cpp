// table: d at sample times (arrays, or a column of a CSV / HDF5 file read by the
// configuration layer, config/tables.hpp), interpolated linearly; outside the table's
// times the first or last value is held.

#include <algorithm>
#include <string>

#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {
namespace {

struct TableDisturbance final : Disturbance {
  std::vector<double> t, v;
  double value(double time) const override {
    if (!(time > t.front())) return v.front();
    if (time >= t.back()) return v.back();
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
    const double s = (time - t[i]) / (t[i + 1] - t[i]);
    return v[i] + s * (v[i + 1] - v[i]);
  }
};

}  // namespace

DisturbanceInfo table_disturbance_info() {
  DisturbanceInfo info;
  info.name = "table";
  info.doc = "d at sample times (arrays, or a column of a CSV / HDF5 file), interpolated linearly";
  const std::vector<double> none;
  info.parameters = {
      {"file", "a CSV file with a header row (a column t and the column named below), or an HDF5 file "
               "(FILE.h5:/dataset, N x 2: t, d); read into the arrays below when the configuration is loaded",
       std::string()},
      {"column", "the CSV column of d; empty: the channel's name (phi .. z), else the second column", std::string()},
      {"t", "sample times, increasing (s)", none},
      {"values", "d at each time (m/s^2 on x, y, z; rad/s^2 on phi, theta, psi)", none},
  };
  info.make = [](const Parameters& p) {
    const std::vector<double>& t = p.times("t", 1, "file");
    const std::vector<double>& v = p.numbers("values");
    if (v.size() != t.size())
      throw std::invalid_argument(p.key("values") + ": " + std::to_string(v.size()) + " values for " +
                                  std::to_string(t.size()) + " times (" + p.key("t") + ")");
    auto d = std::make_shared<TableDisturbance>();
    d->t = t;
    d->v = v;
    return d;
  };
  return info;
}

}  // namespace quadsim
