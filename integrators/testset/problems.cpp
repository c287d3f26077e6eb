#include "quadsim/integrators/testset/problems.hpp"

#include <algorithm>
#include <cmath>

namespace quadsim::testset {
namespace {

// Row-major Jacobian entry (i, j) of an n x n matrix, 0-based.
inline double& at(std::span<double> jac, std::size_t n, std::size_t i, std::size_t j) {
  return jac[i * n + j];
}

std::vector<double> linspace(double a, double b, std::size_t intervals) {
  std::vector<double> t(intervals + 1);
  for (std::size_t i = 0; i <= intervals; ++i) {
    t[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(intervals);
  }
  t.back() = b;
  return t;
}

// ---- HIRES -----------------------------------------------------------------
// Test Set hires.f (feval, jeval): "High Irradiance RESponse" of photomorphogenesis
// (Schaefer 1975), 8 chemical reactants.
class Hires : public OdeSystem {
 public:
  std::size_t dimension() const override { return 8; }

  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
    f[1] = 1.71 * y[0] - 8.75 * y[1];
    f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
    f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
    f[4] = -1.745 * y[4] + 0.43 * (y[5] + y[6]);
    f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
    f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
    f[7] = -f[6];
  }

  bool has_jacobian() const override { return true; }
  void jacobian(double, std::span<const double> y, std::span<double> jac) const override {
    constexpr std::size_t n = 8;
    std::fill(jac.begin(), jac.end(), 0.0);
    at(jac, n, 0, 0) = -1.71;
    at(jac, n, 0, 1) = 0.43;
    at(jac, n, 0, 2) = 8.32;
    at(jac, n, 1, 0) = 1.71;
    at(jac, n, 1, 1) = -8.75;
    at(jac, n, 2, 2) = -10.03;
    at(jac, n, 2, 3) = 0.43;
    at(jac, n, 2, 4) = 0.035;
    at(jac, n, 3, 1) = 8.32;
    at(jac, n, 3, 2) = 1.71;
    at(jac, n, 3, 3) = -1.12;
    at(jac, n, 4, 4) = -1.745;
    at(jac, n, 4, 5) = 0.43;
    at(jac, n, 4, 6) = 0.43;
    at(jac, n, 5, 3) = 0.69;
    at(jac, n, 5, 4) = 1.71;
    at(jac, n, 5, 5) = -280.0 * y[7] - 0.43;
    at(jac, n, 5, 6) = 0.69;
    at(jac, n, 5, 7) = -280.0 * y[5];
    at(jac, n, 6, 5) = 280.0 * y[7];
    at(jac, n, 6, 6) = -1.81;
    at(jac, n, 6, 7) = 280.0 * y[5];
    at(jac, n, 7, 5) = -280.0 * y[7];
    at(jac, n, 7, 6) = 1.81;
    at(jac, n, 7, 7) = -280.0 * y[5];
  }
};

// ---- Van der Pol -------------------------------------------------------------
// Test Set vdpol.f: y1' = y2, y2' = ((1 - y1^2) y2 - y1) / eps, eps = 1e-6
// (the time-scaled form of Hairer-Wanner II, Sect. IV.1).
class VanDerPol : public OdeSystem {
 public:
  static constexpr double kEps = 1.0e-6;

  std::size_t dimension() const override { return 2; }

  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = y[1];
    f[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / kEps;
  }

  bool has_jacobian() const override { return true; }
  void jacobian(double, std::span<const double> y, std::span<double> jac) const override {
    jac[0] = 0.0;                                  // d f1 / d y1
    jac[1] = 1.0;                                  // d f1 / d y2
    jac[2] = (-2.0 * y[0] * y[1] - 1.0) / kEps;    // d f2 / d y1
    jac[3] = (1.0 - y[0] * y[0]) / kEps;           // d f2 / d y2
  }
};

// ---- Robertson -----------------------------------------------------------------
// Test Set rober.f; the same equations are cvRoberts_dns.c's f and Jac (Robertson 1966).
//   y1' = -0.04 y1 + 1e4 y2 y3
//   y2' =  0.04 y1 - 1e4 y2 y3 - 3e7 y2^2
//   y3' =  3e7 y2^2
class Robertson : public OdeSystem {
 public:
  std::size_t dimension() const override { return 3; }

  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
    f[2] = 3.0e7 * y[1] * y[1];
    f[1] = -f[0] - f[2];
  }

  bool has_jacobian() const override { return true; }
  void jacobian(double, std::span<const double> y, std::span<double> jac) const override {
    constexpr std::size_t n = 3;
    at(jac, n, 0, 0) = -0.04;
    at(jac, n, 0, 1) = 1.0e4 * y[2];
    at(jac, n, 0, 2) = 1.0e4 * y[1];
    at(jac, n, 1, 0) = 0.04;
    at(jac, n, 1, 1) = -1.0e4 * y[2] - 6.0e7 * y[1];
    at(jac, n, 1, 2) = -1.0e4 * y[1];
    at(jac, n, 2, 0) = 0.0;
    at(jac, n, 2, 1) = 6.0e7 * y[1];
    at(jac, n, 2, 2) = 0.0;
  }
};

// cvRoberts_dns.c, function g: g1 = y1 - 1e-4, g2 = y3 - 0.01, both directions.
class RobertsonWithRoots : public Robertson {
 public:
  std::size_t root_count() const override { return 2; }
  void roots(double, std::span<const double> y, std::span<double> g) const override {
    g[0] = y[0] - 1.0e-4;
    g[1] = y[2] - 0.01;
  }
};

// ---- Oregonator ------------------------------------------------------------------
// Test Set orego.f (Field and Noyes 1974, Belousov-Zhabotinskii reaction):
//   y1' = s (y2 + y1 (1 - q y1 - y2)),  y2' = (y3 - (1 + y1) y2) / s,  y3' = w (y1 - y3)
// with s = 77.27, q = 8.375e-6, w = 0.161.
class Oregonator : public OdeSystem {
 public:
  static constexpr double kS = 77.27;
  static constexpr double kQ = 8.375e-6;
  static constexpr double kW = 0.161;

  std::size_t dimension() const override { return 3; }

  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = kS * (y[1] + y[0] * (1.0 - kQ * y[0] - y[1]));
    f[1] = (y[2] - (1.0 + y[0]) * y[1]) / kS;
    f[2] = kW * (y[0] - y[2]);
  }

  bool has_jacobian() const override { return true; }
  void jacobian(double, std::span<const double> y, std::span<double> jac) const override {
    constexpr std::size_t n = 3;
    at(jac, n, 0, 0) = kS * (1.0 - 2.0 * kQ * y[0] - y[1]);
    at(jac, n, 0, 1) = kS * (1.0 - y[0]);
    at(jac, n, 0, 2) = 0.0;
    at(jac, n, 1, 0) = -y[1] / kS;
    at(jac, n, 1, 1) = -(1.0 + y[0]) / kS;
    at(jac, n, 1, 2) = 1.0 / kS;
    at(jac, n, 2, 0) = kW;
    at(jac, n, 2, 1) = 0.0;
    at(jac, n, 2, 2) = -kW;
  }
};

// ---- Arenstorf orbit ---------------------------------------------------------------
// Hairer, Norsett, Wanner, Solving Ordinary Differential Equations I, 2nd ed. (1993),
// Sect. II.0: the restricted three-body problem (earth, moon, satellite) in the
// rotating frame, state x = (y1, y2, y1', y2'):
//   y1'' = y1 + 2 y2' - mu' (y1 + mu) / D1 - mu (y1 - mu') / D2
//   y2'' = y2 - 2 y1' - mu' y2 / D1        - mu y2 / D2
//   D1 = ((y1 + mu)^2 + y2^2)^(3/2),  D2 = ((y1 - mu')^2 + y2^2)^(3/2),  mu' = 1 - mu.
class Arenstorf : public OdeSystem {
 public:
  static constexpr double kMu = 0.012277471;  // moon / (earth + moon) mass ratio
  static constexpr double kMuPrime = 1.0 - kMu;

  std::size_t dimension() const override { return 4; }

  void rhs(double, std::span<const double> x, std::span<double> f) const override {
    const double a = x[0] + kMu;       // y1 + mu   (distance to the earth, along y1)
    const double b = x[0] - kMuPrime;  // y1 - mu'  (distance to the moon, along y1)
    const double r1 = std::hypot(a, x[1]);
    const double r2 = std::hypot(b, x[1]);
    const double d1 = r1 * r1 * r1;
    const double d2 = r2 * r2 * r2;
    f[0] = x[2];
    f[1] = x[3];
    f[2] = x[0] + 2.0 * x[3] - kMuPrime * a / d1 - kMu * b / d2;
    f[3] = x[1] - 2.0 * x[2] - kMuPrime * x[1] / d1 - kMu * x[1] / d2;
  }

  bool has_jacobian() const override { return true; }
  void jacobian(double, std::span<const double> x, std::span<double> jac) const override {
    constexpr std::size_t n = 4;
    const double a = x[0] + kMu;
    const double b = x[0] - kMuPrime;
    const double y2 = x[1];
    const double r1sq = a * a + y2 * y2;
    const double r2sq = b * b + y2 * y2;
    const double r1_3 = 1.0 / (r1sq * std::sqrt(r1sq));  // r1^-3
    const double r2_3 = 1.0 / (r2sq * std::sqrt(r2sq));  // r2^-3
    const double r1_5 = r1_3 / r1sq;                     // r1^-5
    const double r2_5 = r2_3 / r2sq;                     // r2^-5
    std::fill(jac.begin(), jac.end(), 0.0);
    at(jac, n, 0, 2) = 1.0;
    at(jac, n, 1, 3) = 1.0;
    // d/dy1 (u r^-3) = r^-3 - 3 u^2 r^-5;  d/dy2 (u r^-3) = -3 u y2 r^-5.
    at(jac, n, 2, 0) = 1.0 - kMuPrime * (r1_3 - 3.0 * a * a * r1_5) - kMu * (r2_3 - 3.0 * b * b * r2_5);
    at(jac, n, 2, 1) = 3.0 * kMuPrime * a * y2 * r1_5 + 3.0 * kMu * b * y2 * r2_5;
    at(jac, n, 2, 3) = 2.0;
    at(jac, n, 3, 0) = 3.0 * kMuPrime * y2 * a * r1_5 + 3.0 * kMu * y2 * b * r2_5;
    at(jac, n, 3, 1) = 1.0 - kMuPrime * (r1_3 - 3.0 * y2 * y2 * r1_5) - kMu * (r2_3 - 3.0 * y2 * y2 * r2_5);
    at(jac, n, 3, 2) = -2.0;
  }
};

const Hires kHiresSystem;
const VanDerPol kVanDerPolSystem;
const Robertson kRobertsonSystem;
const Oregonator kOregonatorSystem;
const Arenstorf kArenstorfSystem;
const RobertsonWithRoots kCvRobertsSystem;

std::vector<TestProblem> make_problems() {
  std::vector<TestProblem> problems;

  {
    TestProblem p;
    p.name = "hires";
    p.description = "HIRES: High Irradiance RESponse, 8 reactants (Schaefer 1975)";
    p.source = "Test Set for IVP Solvers 2.4 (Mazzia, Magherini, Bari), hires.f";
    p.stiff = true;
    p.t0 = 0.0;
    p.t_end = 321.8122;
    p.y0 = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057};
    // hires.f, solut: "computed using true double precision RADAU5 on Cray C90".
    p.reference = {0.7371312573325668e-3, 0.1442485726316185e-3, 0.5888729740967575e-4,
                   0.1175651343283149e-2, 0.2386356198831331e-2, 0.6238968252742796e-2,
                   0.2849998395185769e-2, 0.2850001604814231e-2};
    p.output_times = linspace(p.t0, p.t_end, 100);
    // atol/rtol = 1e-4, about the smallest end values (y3 = 5.9e-5, y2 = 1.4e-4).
    p.atol_per_rtol.assign(8, 1.0e-4);
    p.system = &kHiresSystem;
    problems.push_back(std::move(p));
  }
  {
    TestProblem p;
    p.name = "vdpol";
    p.description = "Van der Pol oscillator, eps = 1e-6 (relaxation oscillation)";
    p.source = "Test Set for IVP Solvers 2.4 (Mazzia, Magherini, Bari), vdpol.f";
    p.stiff = true;
    p.t0 = 0.0;
    p.t_end = 2.0;
    p.y0 = {2.0, 0.0};
    // vdpol.f, solut: "computed using double precision RADAU on an Alphaserver DS20E".
    p.reference = {0.1706167732170483e1, -0.8928097010247975e0};
    p.output_times = linspace(p.t0, p.t_end, 100);
    p.atol_per_rtol.assign(2, 1.0);  // atol = rtol: both components are O(1)
    p.system = &kVanDerPolSystem;
    problems.push_back(std::move(p));
  }
  {
    TestProblem p;
    p.name = "rober";
    p.description = "Robertson chemical kinetics on [0, 1e11]";
    p.source = "Test Set for IVP Solvers 2.4 (Mazzia, Magherini, Bari), rober.f";
    p.stiff = true;
    p.t0 = 0.0;
    p.t_end = 1.0e11;
    p.y0 = {1.0, 0.0, 0.0};
    // rober.f, solut.
    p.reference = {0.2083340149701255e-7, 0.8333360770334713e-13, 0.9999999791665050e0};
    // t = 0 and 4 points per decade from 1e-5 to 1e11.
    p.output_times.push_back(0.0);
    for (int k = -20; k <= 44; ++k) p.output_times.push_back(std::pow(10.0, k / 4.0));
    p.output_times.back() = p.t_end;
    // The Test Set's scd is relative in every component, and y2(1e11) ~ 8e-14: the
    // absolute tolerance must sit below y2 * rtol, hence atol = 1e-14 rtol.
    p.atol_per_rtol.assign(3, 1.0e-14);
    p.system = &kRobertsonSystem;
    problems.push_back(std::move(p));
  }
  {
    TestProblem p;
    p.name = "orego";
    p.description = "Oregonator, Belousov-Zhabotinskii reaction (Field, Noyes 1974)";
    p.source = "Test Set for IVP Solvers 2.4 (Mazzia, Magherini, Bari), orego.f";
    p.stiff = true;
    p.t0 = 0.0;
    p.t_end = 360.0;
    p.y0 = {1.0, 2.0, 3.0};
    // orego.f, solut: "computed using double precision RADAU on an Alphaserver DS20E".
    p.reference = {0.1000814870318523e1, 0.1228178521549917e4, 0.1320554942846706e3};
    p.output_times = linspace(p.t0, p.t_end, 360);
    p.atol_per_rtol.assign(3, 1.0);  // atol = rtol: the components stay >= ~1
    p.system = &kOregonatorSystem;
    problems.push_back(std::move(p));
  }
  {
    TestProblem p;
    p.name = "arenstorf";
    p.description = "Arenstorf orbit (restricted three-body problem), one period";
    p.source = "Hairer, Norsett, Wanner, Solving ODEs I, 2nd ed., Sect. II.0";
    p.stiff = false;
    p.t0 = 0.0;
    p.t_end = 17.0652165601579625588917206249;  // period T (HNW I, Sect. II.0)
    // (y1, y2, y1', y2')(0), HNW I Sect. II.0.
    p.y0 = {0.994, 0.0, 0.0, -2.00158510637908252240537862224};
    p.reference = p.y0;  // the orbit is periodic: y(T) = y(0)
    p.output_times = linspace(p.t0, p.t_end, 200);
    // The coordinates and velocities are O(1) and y2, y1' pass through 0: atol =
    // 1e-3 rtol measures a component absolutely only within 1e-3 of zero. (With atol =
    // rtol, rk45 keeps ~1.5 digits less at rtol 1e-8.)
    p.atol_per_rtol.assign(4, 1.0e-3);
    p.system = &kArenstorfSystem;
    problems.push_back(std::move(p));
  }
  {
    TestProblem p;
    p.name = "cvroberts";
    p.description = "Robertson kinetics with roots y1 = 1e-4, y3 = 0.01 (CVODE example)";
    p.source = "SUNDIALS 6.4.1 examples/cvode/serial/cvRoberts_dns.c and .out";
    p.stiff = true;
    p.t0 = 0.0;
    p.t_end = 4.0e10;
    p.y0 = {1.0, 0.0, 0.0};
    // cvRoberts_dns.c, check_ans: "reference solution computed using a relative
    // tolerance of 1e-8 and absolute tolerance of 1e-14".
    p.reference = {5.2083495894337328e-08, 2.0833399429795671e-13, 9.9999994791629776e-01};
    // The example's output times: T1 = 0.4, tout *= TMULT = 10, NOUT = 12: 0.4 .. 4e10.
    double tout = 0.4;
    for (int k = 0; k < 12; ++k, tout *= 10.0) p.output_times.push_back(std::min(tout, p.t_end));
    p.output_times.back() = p.t_end;
    // cvRoberts_dns.c: RTOL = 1e-4, ATOL = (1e-8, 1e-14, 1e-6).
    p.source_rtol = 1.0e-4;
    // The example leaves h0 to CVODE, whose estimate its first call CVode(tout = T1)
    // scales (cvRoberts_dns.out: "Initial step size = 8.236259832589498e-14").
    p.initial_time_scale = 0.4;
    p.atol_per_rtol = {1.0e-8 / 1.0e-4, 1.0e-14 / 1.0e-4, 1.0e-6 / 1.0e-4};
    // cvRoberts_dns.out of SUNDIALS 6.x (LLNL/sundials, examples/cvode/serial, the
    // CVodePrintAllStats version of commit 5399b9e; the same file as Debian's 6.4.1
    // libsundials-dev): "At t = 2.6391e-01 ... rootsfound[] = 0 1" and
    // "At t = 2.0790e+07 ... rootsfound[] = -1 0".
    p.roots = {{1, +1, 2.6391e-01}, {0, -1, 2.0790e+07}};
    p.system = &kCvRobertsSystem;
    problems.push_back(std::move(p));
  }
  return problems;
}

const std::vector<TestProblem>& registry() {
  static const std::vector<TestProblem> problems = make_problems();
  return problems;
}

}  // namespace

std::vector<double> TestProblem::atol(double rtol) const {
  std::vector<double> result(atol_per_rtol.size());
  for (std::size_t i = 0; i < result.size(); ++i) result[i] = atol_per_rtol[i] * rtol;
  return result;
}

std::vector<const TestProblem*> all_problems() {
  std::vector<const TestProblem*> result;
  for (const TestProblem& p : registry()) result.push_back(&p);
  return result;
}

const TestProblem* find_problem(std::string_view name) {
  for (const TestProblem& p : registry()) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::string problem_names() {
  std::string names;
  for (const TestProblem& p : registry()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

}  // namespace quadsim::testset
