#include "quadsim/integrators/registry.hpp"

#include <array>
#include <stdexcept>

#include "quadsim/integrators/cvode_integrator.hpp"

namespace quadsim {
namespace {

std::unique_ptr<Integrator> make_cvode_bdf(const IntegratorOptions& options) {
  return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::kBdf, options);
}
std::unique_ptr<Integrator> make_cvode_adams(const IntegratorOptions& options) {
  return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::kAdams, options);
}

std::deque<IntegratorInfo>& registry() {
  static std::deque<IntegratorInfo>* entries = new std::deque<IntegratorInfo>{
      {"cvode_bdf", "variable-order BDF (1-5), Newton iteration, dense direct linear solver", "SUNDIALS CVODE", true, 5,
       true, true, make_cvode_bdf},
      {"cvode_adams", "variable-order Adams-Moulton (1-12), fixed-point iteration", "SUNDIALS CVODE", true, 12, true,
       false, make_cvode_adams},
      {"rk45", "Dormand-Prince 5(4), error-controlled, dense output", "Boost.Odeint runge_kutta_dopri5", true, 5, false,
       false, make_rk45_integrator},
      {"rk4", "classical 4th-order Runge-Kutta, fixed step h", "Boost.Odeint runge_kutta4", false, 4, false, false,
       make_rk4_integrator},
  };  // never destroyed: runs may outlive static destruction
  return *entries;
}

}  // namespace

const std::deque<IntegratorInfo>& integrator_registry() { return registry(); }

void add_integrator(IntegratorInfo info) {
  const std::string name(info.name);
  const bool ok = !name.empty() && name.front() >= 'a' && name.front() <= 'z' &&
                  name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos;
  if (!ok) throw std::invalid_argument("integrator name '" + name + "': expected a lower-case identifier");
  if (info.make == nullptr) throw std::invalid_argument("integrator " + name + ": no make function");
  if (find_integrator(name) != nullptr) throw std::invalid_argument("integrator " + name + " is registered already");
  registry().push_back(info);
}

const IntegratorInfo* find_integrator(std::string_view name) {
  for (const IntegratorInfo& info : registry())
    if (info.name == name) return &info;
  return nullptr;
}

std::string integrator_names() {
  std::string names;
  for (const IntegratorInfo& info : registry()) names += (names.empty() ? "" : ", ") + std::string(info.name);
  return names;
}

const IntegratorInfo& integrator_info(std::string_view name) {
  if (const IntegratorInfo* info = find_integrator(name)) return *info;
  throw std::invalid_argument("integrator = '" + std::string(name) + "': expected one of " + integrator_names());
}

std::unique_ptr<Integrator> make_integrator(std::string_view name, const IntegratorOptions& options) {
  return integrator_info(name).make(options);
}

}  // namespace quadsim
