#pragma once
// adaptive: q_j = kbar_j |S_j|, the paper's law as written (docs/model.md §4.3): q sign(S)
// = kbar S, continuous, an extra linear gain.

#include <cmath>

#include "quadsim/controllers/reaching_law.hpp"

namespace quadsim {

struct AdaptiveLaw {
  static constexpr std::string_view kName = "adaptive";
  static constexpr std::string_view kDoc = "q_j = kbar_j |S_j|, the paper's law as written";
  static constexpr LawState kState = LawState::kNone;
  static constexpr bool kFirstOrderSliding = true;
  static double gain(const LawContext& c, int j, double S, double) { return c.params.kbar[j] * std::abs(S); }
  static void prepare(const LawContext& c, const ControllerInputs&, ControllerPreparation& prep) {
    for (int j = 0; j < kChannelCount; ++j) prep.q[j] = gain(c, j, prep.channel[j].S, 0.0);
  }
  static void rates(const LawContext&, const std::array<double, kChannelCount>&, std::array<double, kChannelCount>& v_dot) {
    v_dot.fill(0.0);
  }
};

}  // namespace quadsim
