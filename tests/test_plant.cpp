// Plant, allocation and actuator checks against closed forms (docs/model.md §2, §3).
#include <gtest/gtest.h>

#include <cmath>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/models/actuator.hpp"
#include "quadsim/models/quadrotor.hpp"

namespace quadsim {
namespace {

using namespace plant_index;
constexpr std::array<double, 6> kNoDisturbance{};

TEST(Plant, HoverIsAnEquilibrium) {
  const Quadrotor plant;
  const PlantState rest{};
  PlantState dx;
  plant.derivatives(rest, {plant.params().m * plant.params().g, 0, 0, 0}, 0.0, kNoDisturbance, dx);
  for (double v : dx) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(Plant, HoverWithRotorResidualAndYawIsStillAnEquilibrium) {
  // At rest the gyroscopic terms multiply zero rates.
  const Quadrotor plant;
  PlantState rest{};
  rest[kX] = 3.0;
  rest[kZ] = -1.0;
  PlantState dx;
  plant.derivatives(rest, {plant.params().m * plant.params().g, 0, 0, 0}, 55.0, kNoDisturbance, dx);
  for (double v : dx) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(Plant, FreeFallWithDrag) {
  const Quadrotor plant;
  PlantState s{};
  s[kZDot] = -2.0;
  s[kXDot] = 1.5;
  PlantState dx;
  plant.derivatives(s, {0, 0, 0, 0}, 0.0, kNoDisturbance, dx);
  const auto& p = plant.params();
  EXPECT_NEAR(dx[kZDot], -p.g + p.Kdz / p.m * 2.0, 1e-14);
  EXPECT_NEAR(dx[kXDot], -p.Kdx / p.m * 1.5, 1e-14);
  EXPECT_DOUBLE_EQ(dx[kZ], -2.0);
  EXPECT_DOUBLE_EQ(dx[kX], 1.5);
}

TEST(Plant, CoefficientsFollowSpec) {
  const QuadrotorParams p;
  const ModelCoefficients c = model_coefficients(p);
  EXPECT_LT(c.a3, 0.0);
  EXPECT_GT(c.a6, 0.0);
  EXPECT_DOUBLE_EQ(c.a3, -p.Jr / p.Jx);
  EXPECT_DOUBLE_EQ(c.a6, p.Jr / p.Jy);
  EXPECT_DOUBLE_EQ(c.a1, (p.Jy - p.Jz) / p.Jx);
  EXPECT_DOUBLE_EQ(c.a11, -p.Kdz / p.m);
  EXPECT_DOUBLE_EQ(c.b1, p.l / p.Jx);
  EXPECT_DOUBLE_EQ(c.b3, 1.0 / p.Jz);
}

TEST(Plant, OddFrictionOpposesMotion) {
  const Quadrotor squared({}, Friction::kSquared);
  const Quadrotor odd({}, Friction::kOdd);
  PlantState s{};
  s[kPhiDot] = -3.0;
  PlantState d_sq, d_odd;
  const Inputs u{0, 0, 0, 0};
  squared.derivatives(s, u, 0.0, kNoDisturbance, d_sq);
  odd.derivatives(s, u, 0.0, kNoDisturbance, d_odd);
  const double a2 = squared.coefficients().a2;
  EXPECT_DOUBLE_EQ(d_sq[kPhiDot], a2 * 9.0);    // paper: a2 phi_dot^2 (< 0 whatever the sign)
  EXPECT_DOUBLE_EQ(d_odd[kPhiDot], -a2 * 9.0);  // v|v|: opposes the negative rate
}

TEST(Allocation, InverseRoundTrip) {
  const RotorAllocation alloc{QuadrotorParams{}};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double sum = 0.0;
      for (int k = 0; k < 4; ++k) sum += alloc.matrix()[i][k] * alloc.inverse()[k][j];
      EXPECT_NEAR(sum, i == j ? 1.0 : 0.0, 1e-12) << i << "," << j;
    }
  const Inputs u{5.0, 0.1, -0.2, 0.01};
  const Inputs back = alloc.inputs_from_squared_speeds(alloc.squared_speeds(u));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], u[i], 1e-12 * (1 + std::abs(u[i])));
}

TEST(Allocation, RotorResidualOfYawTorque) {
  const QuadrotorParams p;
  const RotorAllocation alloc{p};
  const RotorSpeeds hover = alloc.rotor_speeds({p.m * p.g, 0, 0, 0});
  for (double om : hover) EXPECT_NEAR(om, std::sqrt(p.m * p.g / (4 * p.Kp)), 1e-9);
  EXPECT_NEAR(rotor_speed_residual(hover), 0.0, 1e-9);
  // Yaw torque speeds up rotors 1, 3 and slows 2, 4: positive residual.
  EXPECT_GT(rotor_speed_residual(alloc.rotor_speeds({p.m * p.g, 0, 0, 0.01})), 0.0);
}

TEST(Actuator, SaturatedClampsRotorSpeeds) {
  ActuatorParams ap;
  ap.kind = ActuatorKind::kSaturated;
  ap.omega_max = 250.0;
  const QuadrotorParams p;
  const Actuator act(ap, p);
  const ActuatorOutput out = act.apply({40.0, 0, 0, 0}, {});  // far above 4 Kp 250^2 = 7.46 N
  for (double om : out.rotor_speeds) EXPECT_DOUBLE_EQ(om, 250.0);
  EXPECT_NEAR(out.applied[0], 4 * p.Kp * 250.0 * 250.0, 1e-12);
  const ActuatorOutput hover = act.apply({p.m * p.g, 0, 0, 0}, {});
  EXPECT_NEAR(hover.applied[0], p.m * p.g, 1e-12);
}

// One rotor of eq. (15) at constant voltage, as an ODE.
class ConstantVoltageRotor final : public OdeSystem {
 public:
  ConstantVoltageRotor(const Actuator& act, double volts) : act_(act), volts_(volts) {}
  std::size_t dimension() const override { return 1; }
  void rhs(double, std::span<const double> x, std::span<double> dx) const override {
    dx[0] = act_.rotor_acceleration(x[0], volts_);
  }

 private:
  const Actuator& act_;
  double volts_;
};

TEST(Actuator, DcMotorReachesClosedFormSteadySpeed) {
  ActuatorParams ap;
  ap.kind = ActuatorKind::kDcMotor;
  const Actuator act(ap, QuadrotorParams{});
  const DcMotorParams& mp = ap.motor;
  const double volts = 7.0;
  // Steady state of eq. (15): beta2 Om^2 + beta1 Om + beta0 - b V = 0, positive root.
  const double r1 = (-mp.beta1 + std::sqrt(mp.beta1 * mp.beta1 + 4 * mp.beta2 * (mp.b * volts - mp.beta0))) /
                    (2 * mp.beta2);
  const double r2 = (-mp.beta1 - std::sqrt(mp.beta1 * mp.beta1 + 4 * mp.beta2 * (mp.b * volts - mp.beta0))) /
                    (2 * mp.beta2);
  EXPECT_NEAR(act.steady_speed(volts), r1, 1e-9 * r1);

  // Riccati closed form from rest: (Om - r1)/(Om - r2) = (r1/r2) exp(-beta2 (r1 - r2) t).
  const ConstantVoltageRotor rotor(act, volts);
  IntegratorOptions opts;
  opts.rtol = 1e-10;
  opts.atol = 1e-10;
  const std::vector<double> x0{0.0};
  const std::vector<double> times{0.01, 0.05, 0.2, 2.0};
  const auto res = make_integrator("cvode_bdf", opts)->integrate(rotor, 0.0, x0, 2.0, times);
  ASSERT_EQ(res.output.size(), times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double ratio = r1 / r2 * std::exp(-mp.beta2 * (r1 - r2) * times[i]);
    const double expected = (r1 - ratio * r2) / (1.0 - ratio);
    EXPECT_NEAR(res.output.state(i)[0], expected, 1e-6 * r1) << "t = " << times[i];
  }
  EXPECT_NEAR(res.output.state(3)[0], r1, 1e-6 * r1);
}

TEST(Actuator, DcMotorSpeedLoopHoldsHoverSpeed) {
  ActuatorParams ap;
  ap.kind = ActuatorKind::kDcMotor;
  const QuadrotorParams p;
  const Actuator act(ap, p);
  const RotorSpeeds hover = act.hover_speeds();
  std::array<double, 4> d{};
  act.rotor_derivatives({p.m * p.g, 0, 0, 0}, hover, d);
  for (double v : d) EXPECT_NEAR(v, 0.0, 1e-9);
  const ActuatorOutput out = act.apply({0, 0, 0, 0}, hover);
  EXPECT_NEAR(out.applied[0], p.m * p.g, 1e-12);
}

}  // namespace
}  // namespace quadsim
