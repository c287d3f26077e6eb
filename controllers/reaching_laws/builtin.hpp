#pragma once
// The built-in reaching laws, one file each (docs/extending.md §4), in the order of the
// ReachingLaw values (controllers/smc_params.hpp): the registry's first entries and the
// laws the closed loop compiles a right-hand side for.

#include "quadsim/controllers/reaching_laws/adaptive.hpp"
#include "quadsim/controllers/reaching_laws/adaptive_integral.hpp"
#include "quadsim/controllers/reaching_laws/adaptive_offset.hpp"
#include "quadsim/controllers/reaching_laws/nominal.hpp"
#include "quadsim/controllers/reaching_laws/super_twisting.hpp"

namespace quadsim {

using BuiltinReachingLaws =
    ReachingLawList<NominalLaw, AdaptiveLaw, AdaptiveOffsetLaw, AdaptiveIntegralLaw, SuperTwistingLaw>;

template <class... Laws>
constexpr std::array<std::string_view, sizeof...(Laws)> law_names(ReachingLawList<Laws...>) {
  return {Laws::kName...};
}
// The built-in laws' names, in ReachingLaw order (laws added at run time: reaching_law_registry()).
inline constexpr auto kReachingLawNames = law_names(BuiltinReachingLaws{});

}  // namespace quadsim
