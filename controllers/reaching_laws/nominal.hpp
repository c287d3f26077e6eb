#pragma once
// nominal: q_j = q0, the paper's comparison controller (docs/model.md §4.3).

#include <cmath>

#include "quadsim/controllers/reaching_law.hpp"

namespace quadsim {

struct NominalLaw {
  static constexpr std::string_view kName = "nominal";
  static constexpr std::string_view kDoc = "q_j = q0, the paper's comparison controller";
  static constexpr LawState kState = LawState::kNone;
  static constexpr bool kFirstOrderSliding = true;
  static double gain(const LawContext& c, int, double, double) { return c.params.q0; }
  static void prepare(const LawContext& c, const ControllerInputs&, ControllerPreparation& prep) {
    prep.q.fill(c.params.q0);
  }
  static void rates(const LawContext&, const std::array<double, kChannelCount>&, std::array<double, kChannelCount>& v_dot) {
    v_dot.fill(0.0);
  }
};

}  // namespace quadsim
