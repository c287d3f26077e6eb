#pragma once
// The integrators the engine offers, listed once (docs/model.md §8). Everything that
// needs to know what an integrator is (adaptive or fixed-step, its order, whether it
// uses a Jacobian) asks here instead of comparing names.

#include <deque>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "quadsim/integrators/integrator.hpp"

namespace quadsim {

struct IntegratorInfo {
  std::string_view name;         // configuration value of integrator.name
  std::string_view method;       // one line for help texts and summaries
  std::string_view library;      // where the method comes from
  bool adaptive = true;          // error-controlled (rtol, atol); false: fixed step h
  int order = 0;                 // classical order; for variable-order methods the highest
  bool variable_order = false;   // CVODE's BDF (1-5) and Adams (1-12)
  bool uses_jacobian = false;    // Newton iteration on a Jacobian (analytic or difference quotient)
  std::unique_ptr<Integrator> (*make)(const IntegratorOptions&) = nullptr;
};

// Every integrator, in documentation order: cvode_bdf, cvode_adams, rk45, rk4, then those
// added. The entries never move (a reference to one stays valid).
const std::deque<IntegratorInfo>& integrator_registry();

// Adds an integrator (docs/extending.md §5): its name becomes a value of integrator.name
// (name, method and library are views: of string literals, or of text that outlives the
// process's runs).
// Throws std::invalid_argument for a name taken, not a lower-case identifier, or no make.
// Before the runs that use it, not while another thread reads the registry.
void add_integrator(IntegratorInfo info);

// nullptr for an unknown name.
const IntegratorInfo* find_integrator(std::string_view name);

// Throws std::invalid_argument naming the valid names for an unknown name.
const IntegratorInfo& integrator_info(std::string_view name);

// "cvode_bdf, cvode_adams, rk45, rk4", for messages.
std::string integrator_names();

// Throws std::invalid_argument naming the valid names for an unknown name, and for
// invalid options (see Integrator::Integrator).
std::unique_ptr<Integrator> make_integrator(std::string_view name, const IntegratorOptions& options);

}  // namespace quadsim
