#pragma once
// CVODE backends of docs/model.md §8 (SUNDIALS 6; Hindmarsh et al., ACM TOMS 31(3), 2005):
//   cvode_bdf   variable-order (1-5) BDF, Newton iteration, dense direct linear solver,
//               analytic Jacobian when the system has one, else CVODE's difference quotient;
//   cvode_adams variable-order (1-12) Adams-Moulton, fixed-point (functional) iteration.
// The Integrator keeps no state: each session (start(), integrate()) builds its own CVODE
// instance, which reset() re-initialises (CVodeReInit) instead of building it again.

#include <string_view>

#include "quadsim/integrators/integrator.hpp"

namespace quadsim {

class CvodeIntegrator final : public Integrator {
 public:
  enum class Method { kBdf, kAdams };

  CvodeIntegrator(Method method, const IntegratorOptions& options);

  std::string_view name() const override;
  Method method() const { return method_; }

 private:
  std::unique_ptr<IntegratorSession> make_session(const OdeSystem& system, double t0,
                                                  std::span<const double> x0) const override;
  Method method_;
};

}  // namespace quadsim
