#pragma once
// Reaching laws (docs/model.md §4.3, §4.6) as a registry (docs/extending.md §4): each law
// is one file under controllers/reaching_laws/, a type with its name, the states it adds
// to the closed loop and three functions: prepare() (its part of the controller's
// preparation: the gains q_j from S_j and its states, the derivatives of gain states,
// what it adds to w_j), rates() (the derivatives of integral states, from the switch
// values) and gain() (one channel's q_j, for the equivalent values of event mode). The
// built-in laws are listed once, in BuiltinReachingLaws (controllers/reaching_laws/builtin.hpp):
// their entries in the registry and the closed loop's right-hand sides compiled for each
// (docs/performance.md §10) are made from that list. A law added at run time
// (reaching_law_registry().add) runs through the right-hand side that reads its
// functions through pointers.

#include <array>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "quadsim/controllers/controller_signals.hpp"
#include "quadsim/controllers/smc_params.hpp"

namespace quadsim {

// The states a law adds to the closed loop (docs/model.md §6), six, one per channel.
enum class LawState {
  kNone,
  kGain,      // q_j, the gain itself (aux columns q_phi .. q_z, units of S per s; q_j(0) = q0)
  kIntegral,  // v_j, added to w_j (aux columns v_phi .. v_z, units of S per s; v_j(0) = 0)
};

struct ReachingLawInfo;

// What a law's functions read besides the signals: the controller's parameters and the
// super-twisting gains in use (Levant's rule applied), and the law's own entry.
struct LawContext {
  const SmcParams& params;
  const std::array<SuperTwistingGains, kChannelCount>& st_gains;
  const ReachingLawInfo* law;
};

// A law in the registry. prepare() writes prep.q (every channel) and, for gain states,
// prep.q_dot; it may add to prep.base (an integral state's v_j); prep.q_dot is zero
// on entry. rates() writes the integral states' derivatives from the switch values
// (zeros for a law without them). gain() is one channel's q_j.
struct ReachingLawInfo {
  std::string name;
  std::string doc;
  LawState state = LawState::kNone;
  // Whether S_j = 0 carries a first-order sliding mode (false for super-twisting, whose
  // switching term vanishes there: event mode holds its second-order sets, docs/event_mode.md §10).
  bool first_order_sliding = true;
  void (*prepare)(const LawContext&, const ControllerInputs&, ControllerPreparation&) = nullptr;
  void (*rates)(const LawContext&, const std::array<double, kChannelCount>& sw,
                std::array<double, kChannelCount>& v_dot) = nullptr;
  double (*gain)(const LawContext&, int channel, double S, double state) = nullptr;
};

// A compile-time list of law types (each with kName, kDoc, kState, kFirstOrderSliding
// and static prepare, rates and gain): the built-in ones are BuiltinReachingLaws.
template <class... Laws>
struct ReachingLawList {
  static constexpr std::size_t size = sizeof...(Laws);
};

// The entry of a law type.
template <class Law>
ReachingLawInfo reaching_law_info_of() {
  return {std::string(Law::kName), std::string(Law::kDoc), Law::kState, Law::kFirstOrderSliding, &Law::prepare,
          &Law::rates, &Law::gain};
}

class ReachingLawRegistry {
 public:
  ReachingLawRegistry();
  // Adds a law; its ReachingLaw value is its index. Throws std::invalid_argument for a
  // name taken, not a lower-case identifier, or a missing function.
  ReachingLaw add(ReachingLawInfo info);
  // nullptr for a value not in the registry.
  const ReachingLawInfo* find(ReachingLaw law) const;
  std::optional<ReachingLaw> find(std::string_view name) const;
  std::vector<std::string> names() const;
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<const ReachingLawInfo>> laws_;  // never removed: pointers stay valid
};

ReachingLawRegistry& reaching_law_registry();
// The entry of a law; throws std::invalid_argument for a value not in the registry.
const ReachingLawInfo& reaching_law_info(ReachingLaw law);
std::string_view reaching_law_name(ReachingLaw law);

}  // namespace quadsim
