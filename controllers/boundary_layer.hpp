#pragma once
// The boundary layer's switching function tanh(S/epsilon) (docs/model.md §4.2), one value
// or the six channels' at once. The arithmetic is written out (docs/performance.md §7):
// within 2.5 ulp of the exact tanh (tested), and the same double for a value whether it
// is computed alone or among six.

#include <array>

namespace quadsim {

double boundary_layer_tanh(double x);
// y[j] = boundary_layer_tanh(x[j]), two lanes at a time where the processor has SSE2.
void boundary_layer_tanh(const std::array<double, 6>& x, std::array<double, 6>& y);

}  // namespace quadsim
