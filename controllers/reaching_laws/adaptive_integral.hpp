#pragma once
// adaptive_integral: the gain is a state, q_j_dot = kbar_j |S_j|, q_j(0) = q0: the standard
// Lyapunov adaptive law (docs/model.md §4.3).

#include <cmath>

#include "quadsim/controllers/reaching_law.hpp"

namespace quadsim {

struct AdaptiveIntegralLaw {
  static constexpr std::string_view kName = "adaptive_integral";
  static constexpr std::string_view kDoc = "a state: q_j_dot = kbar_j |S_j|, q_j(0) = q0";
  static constexpr LawState kState = LawState::kGain;
  static constexpr bool kFirstOrderSliding = true;
  static double gain(const LawContext&, int, double, double state) { return state; }
  static void prepare(const LawContext& c, const ControllerInputs& in, ControllerPreparation& prep) {
    for (int j = 0; j < kChannelCount; ++j) {
      prep.q[j] = in.q_state[j];
      prep.q_dot[j] = c.params.kbar[j] * std::abs(prep.channel[j].S);
    }
  }
  static void rates(const LawContext&, const std::array<double, kChannelCount>&, std::array<double, kChannelCount>& v_dot) {
    v_dot.fill(0.0);
  }
};

}  // namespace quadsim
