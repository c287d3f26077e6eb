#pragma once
// Options and gains of the backstepping sliding-mode controller (docs/model.md §4).
// Channel order everywhere: phi, theta, psi, x, y, z.

#include <array>
#include <string_view>

namespace quadsim {

inline constexpr int kChannelCount = 6;
namespace channel {
inline constexpr int kPhi = 0, kTheta = 1, kPsi = 2, kX = 3, kY = 4, kZ = 5;
}
inline constexpr std::array<std::string_view, kChannelCount> kChannelNames = {"phi", "theta", "psi",
                                                                              "x",   "y",     "z"};

// Switching function (docs/model.md §4.2)
enum class Switching { kSign, kSat, kTanh };
inline constexpr std::array<std::string_view, 3> kSwitchingNames = {"sign", "sat", "tanh"};

// Reaching-law gain (docs/model.md §4.3): an index into the reaching-law registry
// (controllers/reaching_law.hpp), whose first entries are the built-in laws named here;
// a law added at run time takes the next value.
enum class ReachingLaw { kNominal, kAdaptive, kAdaptiveOffset, kAdaptiveIntegral, kSuperTwisting };

// Switching treatment (docs/model.md §7, docs/event_mode.md)
enum class SwitchingMode { kSmooth, kEvent };
inline constexpr std::array<std::string_view, 2> kSwitchingModeNames = {"smooth", "event"};

// Discretisation of a sampled controller's switching (docs/model.md §15.5): explicit,
// sw_k = sw(S_k); implicit, sw_k in Sgn(S_(k+1)) with S_(k+1) predicted one sample ahead.
enum class Discretization { kExplicit, kImplicit };
inline constexpr std::array<std::string_view, 2> kDiscretizationNames = {"explicit", "implicit"};

using ChannelGains = std::array<double, kChannelCount>;

struct SmcParams {
  ReachingLaw reaching_law = ReachingLaw::kNominal;
  Switching switching = Switching::kTanh;
  SwitchingMode switching_mode = SwitchingMode::kSmooth;
  double epsilon = 0.01;  // boundary-layer width of sat / tanh (units of S)

  ChannelGains c = {10, 10, 10, 2, 2, 2};           // surface slope c_j (1/s)
  ChannelGains k = {10, 10, 10, 2, 2, 2};           // linear reaching gain k_j (1/s)
  ChannelGains kbar = {2, 2, 2, 1.5, 1.5, 1.5};     // adaptive gain kbar_j
  double q0 = 2.0;                                  // switching gain q0 (units of S per s)

  // super_twisting (docs/model.md §4.6): w_j = -k1_j |S_j|^(1/2) sw_j + v_j + ..., v_j_dot = -k2_j sw_j.
  // A gain of 0 takes Levant's rule for |d_dot| <= st_lipschitz: k1 = 1.5 sqrt(L), k2 = 1.1 L.
  double st_lipschitz = 2.0;         // L, bound of the disturbance's derivative (units of S per s^2)
  ChannelGains st_k1 = {0, 0, 0, 0, 0, 0};  // units of S^(1/2) per s
  ChannelGains st_k2 = {0, 0, 0, 0, 0, 0};  // units of S per s^2

  // Sampled-data control (docs/model.md §15): 0 is the continuous controller.
  double sample_rate = 0.0;  // Hz
  long delay_samples = 0;    // 0, or 1: the control computed at t_k acts from t_(k+1)
  Discretization discretization = Discretization::kExplicit;

  double tilt_max_deg = 35.0;        // clamp of the attitude inversion (deg)
  double filter_wn = 20.0;           // command filter natural frequency (rad/s)
  double filter_zeta = 1.0;          // command filter damping
  double cos_tilt_floor = 0.1;       // cc = max(cos phi cos theta, this)
  double thrust_floor_factor = 0.1;  // U1' = max(U1, this * m * g)
};

}  // namespace quadsim
