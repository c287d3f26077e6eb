#pragma once
// adaptive_offset: q_j = q0 + kbar_j |S_j|, one reading of the paper's table 4.1 (docs/model.md §4.3).

#include <cmath>

#include "quadsim/controllers/reaching_law.hpp"

namespace quadsim {

struct AdaptiveOffsetLaw {
  static constexpr std::string_view kName = "adaptive_offset";
  static constexpr std::string_view kDoc = "q_j = q0 + kbar_j |S_j|";
  static constexpr LawState kState = LawState::kNone;
  static constexpr bool kFirstOrderSliding = true;
  static double gain(const LawContext& c, int j, double S, double) { return c.params.q0 + c.params.kbar[j] * std::abs(S); }
  static void prepare(const LawContext& c, const ControllerInputs&, ControllerPreparation& prep) {
    for (int j = 0; j < kChannelCount; ++j) prep.q[j] = gain(c, j, prep.channel[j].S, 0.0);
  }
  static void rates(const LawContext&, const std::array<double, kChannelCount>&, std::array<double, kChannelCount>& v_dot) {
    v_dot.fill(0.0);
  }
};

}  // namespace quadsim
