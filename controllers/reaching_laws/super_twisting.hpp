#pragma once
// super_twisting: the second-order algorithm (Levant 1993; docs/model.md §4.6),
//   w_j = -k1_j |S_j|^(1/2) sw_j + v_j + ...,  v_j_dot = -k2_j sw_j:
// q_j = k1_j |S_j|^(1/2), an integral state v_j added to w_j.

#include <cmath>

#include "quadsim/controllers/reaching_law.hpp"

namespace quadsim {

struct SuperTwistingLaw {
  static constexpr std::string_view kName = "super_twisting";
  static constexpr std::string_view kDoc = "second order: q_j = k1_j |S_j|^(1/2), v_j_dot = -k2_j sw_j";
  static constexpr LawState kState = LawState::kIntegral;
  static constexpr bool kFirstOrderSliding = false;
  static double gain(const LawContext& c, int j, double S, double) { return c.st_gains[j].k1 * std::sqrt(std::abs(S)); }
  static void prepare(const LawContext& c, const ControllerInputs& in, ControllerPreparation& prep) {
    for (int j = 0; j < kChannelCount; ++j) {
      prep.q[j] = c.st_gains[j].k1 * std::sqrt(std::abs(prep.channel[j].S));
      prep.base[j] += in.v_state[j];  // the integral term of docs/model.md §4.6
    }
  }
  static void rates(const LawContext& c, const std::array<double, kChannelCount>& sw,
                    std::array<double, kChannelCount>& v_dot) {
    for (int j = 0; j < kChannelCount; ++j) v_dot[j] = -c.st_gains[j].k2 * sw[j];
  }
};

}  // namespace quadsim
