#pragma once
// Vehicle parameters of docs/model.md §2 (Bouadi, Bouchoucha & Tadjine 2007) and the model
// coefficients a1..a11, b1..b3 of the paper's state-space model (eq. 36 ff.).

#include <array>
#include <string_view>

namespace quadsim {

struct QuadrotorParams {
  double m = 0.486;          // mass (kg)
  double g = 9.81;           // gravity (m/s^2)
  double l = 0.25;           // arm length (m)
  double Jx = 3.8278e-3;     // body inertia about x (kg m^2)
  double Jy = 3.8288e-3;     // body inertia about y (kg m^2)
  double Jz = 7.6566e-3;     // body inertia about z (kg m^2)
  double Jr = 2.8385e-5;     // rotor inertia (kg m^2)
  double Kp = 2.9842e-5;     // thrust factor (N s^2)
  double Kd = 3.2320e-7;     // rotor drag factor (N m s^2)
  double Kax = 5.5670e-4;    // aerodynamic friction, roll (N m s^2)
  double Kay = 5.5670e-4;    // aerodynamic friction, pitch (N m s^2)
  double Kaz = 6.3540e-4;    // aerodynamic friction, yaw (N m s^2)
  double Kdx = 5.5670e-4;    // translational drag, x (N s/m)
  double Kdy = 5.5670e-4;    // translational drag, y (N s/m)
  double Kdz = 6.3540e-4;    // translational drag, z (N s/m)
};

// The coefficients of docs/model.md §2. Note a6 = +Jr/Jy (the paper prints -Jr/Jy).
struct ModelCoefficients {
  double a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11;
  double b1, b2, b3;
};

ModelCoefficients model_coefficients(const QuadrotorParams& p);

// `friction` option (docs/model.md §3.3): the paper's squared terms a*v^2, or v*|v|.
enum class Friction { kSquared, kOdd };
inline constexpr std::array<std::string_view, 2> kFrictionNames = {"squared", "odd"};

// `actuator` option (docs/model.md §3.4).
enum class ActuatorKind { kIdeal, kSaturated, kDcMotor };
inline constexpr std::array<std::string_view, 3> kActuatorNames = {"ideal", "saturated", "dc_motor"};

// The configuration a right-hand side evaluates (docs/performance.md §10). The members
// the right-hand side calls take it as a template parameter K and ask K for the friction
// form and the actuator: this one passes the parameters' values through, as read at run
// time; the closed loop also compiles its right-hand side with these fixed at compile
// time (controllers/smc_params.hpp, FixedChoice), so that they fold away.
struct RuntimeModelChoice {
  static Friction friction(Friction configured) { return configured; }
  static ActuatorKind actuator(ActuatorKind configured) { return configured; }
};

// DC motor of the paper's eq. (15), per rotor, with Bouadi's constants, and its
// speed loop (docs/model.md §3.4).
struct DcMotorParams {
  double b = 280.19;        // input gain (rad/s^2 per V)
  double beta0 = 189.63;    // constant loss (rad/s^2)
  double beta1 = 6.0612;    // linear loss (1/s)
  double beta2 = 0.0122;    // quadratic loss (1/rad)
  double k_m = 50.0;        // speed-loop gain (1/s)
  double v_min = 0.0;       // voltage clamp (V)
  double v_max = 12.0;      // voltage clamp (V)
};

struct ActuatorParams {
  ActuatorKind kind = ActuatorKind::kIdeal;
  double omega_min = 0.0;    // rotor speed clamp of `saturated` (rad/s)
  double omega_max = 400.0;  // rotor speed clamp of `saturated` (rad/s)
  DcMotorParams motor;
};

}  // namespace quadsim
