#include "quadsim/analysis/integrator_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "quadsim/analysis/order_fit.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim::study {

namespace {

template <std::size_t N>
std::array<double, N> nan_array() {
  std::array<double, N> a;
  a.fill(kNaN);
  return a;
}

// "1.50000" -> "1.5", "2.000" -> "2".
std::string without_trailing_zeros(std::string digits) {
  if (digits.find('.') == std::string::npos) return digits;
  digits.erase(digits.find_last_not_of('0') + 1);
  if (digits.back() == '.') digits.pop_back();
  return digits;
}

}  // namespace

std::string scientific(double v) {
  // Six significant digits as {:g} has them (atol = rtol * 1e-2 is 1.0000000000000002e-06
  // for rtol 1e-4), the exponent without its '+' and leading zeros.
  if (!std::isfinite(v)) return fmt::format("{}", v);
  const std::string s = fmt::format("{:.5e}", v);
  const auto e = s.find('e');
  std::string exponent = s.substr(e + 1), sign;
  if (exponent[0] == '-') sign = "-";
  exponent.erase(0, 1);
  exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
  return without_trailing_zeros(s.substr(0, e)) + "e" + sign + exponent;
}

std::string decimal(double v) {
  if (!std::isfinite(v) || v == 0.0) return fmt::format("{}", v);
  // Six significant digits: as many decimals as the first digit's place needs.
  const int first_digit = static_cast<int>(std::floor(std::log10(std::abs(v))));
  return without_trailing_zeros(fmt::format("{:.{}f}", v, std::max(0, 5 - first_digit)));
}

std::string run_name(const Setting& s) {
  if (s.reference) return "reference";
  if (!integrator_info(s.integrator).adaptive) return s.integrator + "_h" + decimal(s.h);
  return s.integrator + "_rtol" + scientific(s.rtol);
}

std::string setting_label(const Setting& s) {
  if (!integrator_info(s.integrator).adaptive) return "h " + decimal(s.h);
  return "rtol " + scientific(s.rtol);
}

long event_count(const Summary& s) {
  long n = 0;
  for (const long k : s.events_by_kind) n += k;
  return n;
}

Summary summarize(const Setting& setting, const Scenario& scenario, const RunResult& run,
                  const RunResult* reference, const Summary* reference_summary) {
  Summary s;
  s.setting = setting;
  s.name = run_name(setting);
  s.status = run.status;
  s.stats = run.stats;
  // Event mode too is compared over the whole run: with the robust equivalent values
  // and re-armed roots its decisions are reproducible (docs/model.md §11).
  s.accuracy_window = Window{0.0, scenario.t_final};
  s.tracking_window = Window{0.0, scenario.t_final};
  s.chattering_window = default_window(scenario);
  s.max_error = nan_array<12>();
  s.tv_grid = s.tv_steps = s.hf_share = nan_array<4>();
  s.zc_grid = s.zc_steps = nan_array<6>();
  for (const SwitchEvent& e : run.events) ++s.events_by_kind[static_cast<int>(e.kind)];
  if (!s.ok()) return s;

  if (reference) {
    const AccuracyMetrics a = state_accuracy(run, *reference, s.accuracy_window);
    s.max_error = a.max_abs_error;
    s.max_error_angles_positions = s.max_error_rates = 0.0;
    for (std::size_t c = 0; c < 12; ++c) {
      double& m = c % 2 == 0 ? s.max_error_angles_positions : s.max_error_rates;
      m = std::max(m, a.max_abs_error[c]);
    }
  }
  const TrackingMetrics tr = tracking_metrics(run, s.tracking_window);
  s.rms_position_error = tr.position.rms;
  s.max_position_error = tr.position.max;
  if (reference_summary && reference_summary->rms_position_error > 0.0)
    s.rms_position_error_change = s.rms_position_error / reference_summary->rms_position_error - 1.0;

  // NaN where a figure cannot be computed on this grid (summary_metrics says why).
  const SummaryMetrics m = summary_metrics(run, scenario);
  if (m.chattering) {
    s.tv_grid = m.chattering->control_total_variation_per_s;
    s.zc_grid = m.chattering->surface_zero_crossings_per_s;
  }
  if (m.high_frequency_share) s.hf_share = *m.high_frequency_share;
  if (m.accepted_steps) {
    s.tv_steps = m.accepted_steps->control_total_variation_per_s;
    s.zc_steps = m.accepted_steps->surface_zero_crossings_per_s;
  }
  return s;
}

std::string num(double v, const char* spec) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("-");
}

std::string percent(double share) {
  return std::isfinite(share) ? fmt::format("{:+.1f}%", 100.0 * share) : std::string("-");
}

static double relative(double v, double ref) { return ref != 0.0 ? v / ref - 1.0 : kNaN; }

// Largest error in the angles and positions (even state columns) of run against other.
static double angles_positions_distance(const RunResult& run, const RunResult& other, Window w) {
  const AccuracyMetrics a = state_accuracy(run, other, w);
  double m = 0.0;
  for (std::size_t c = 0; c < 12; c += 2) m = std::max(m, a.max_abs_error[c]);
  return m;
}

// Statements about what the numbers show: per integrator, the change of the chattering
// figure over its sweep (against its own tightest run) and of the state error; then the
// tightest runs of all integrators against each other and the reference.
Verdict verdict(const StudyData& d) {
  Verdict result;
  std::string& out = result.text;
  const std::size_t k = kShownControl;
  const Summary& ref = d.reference;
  const double pct = 100.0 * kAgreementShare;
  out += fmt::format(
      "TV of U2 on [{:g}, {:g}] s in the reference: {:.4g} N/s on accepted steps, {:.4g} N/s on the {:g} s output "
      "grid ({} on the grid).\n",
      ref.chattering_window.t_a, ref.chattering_window.t_b, ref.tv_steps[k], ref.tv_grid[k],
      d.reference_scenario.output_dt, percent(relative(ref.tv_grid[k], ref.tv_steps[k])));

  std::vector<std::size_t> tightest;  // index into summaries, one per integrator with a finished run
  std::vector<std::string> unchanged, dependent, under_resolved, no_run, single;
  bool any_failed = false;
  double worst_tracking = 0.0;
  for (const std::string& integ : d.integrators) {
    std::vector<std::size_t> sweep;
    long failed = 0;
    for (std::size_t i = 0; i < d.summaries.size(); ++i) {
      const Summary& s = d.summaries[i];
      if (s.setting.integrator != integ) continue;
      if (s.ok()) {
        sweep.push_back(i);
        worst_tracking = std::max(worst_tracking, std::abs(s.rms_position_error_change));
      } else {
        ++failed;
      }
    }
    any_failed = any_failed || failed > 0;
    const bool fixed_step = !integrator_info(integ).adaptive;
    std::sort(sweep.begin(), sweep.end(), [&](std::size_t a, std::size_t b) {  // loosest first
      const Setting &sa = d.summaries[a].setting, &sb = d.summaries[b].setting;
      return fixed_step ? sa.h > sb.h : sa.rtol > sb.rtol;
    });
    const std::string failed_text =
        failed > 0 ? fmt::format(" {} run{} did not finish (see status).", failed, failed > 1 ? "s" : "") : "";
    if (sweep.empty()) {
      out += fmt::format("{}: no run finished.{}\n", integ, failed_text);
      no_run.push_back(integ);
      continue;
    }
    tightest.push_back(sweep.back());
    const Summary& loose = d.summaries[sweep.front()];
    const Summary& tight = d.summaries[sweep.back()];
    if (sweep.size() == 1) {
      single.push_back(integ);
      out += fmt::format("{}: one finished setting ({}), no sweep: TV of U2 {:.4g} N/s on accepted steps, {:.4g} N/s "
                         "on the grid; state error (angles, positions) {}.{}\n",
                         integ, setting_label(tight.setting), tight.tv_steps[k], tight.tv_grid[k],
                         num(tight.max_error_angles_positions), failed_text);
      continue;
    }
    out += fmt::format("{}: TV of U2 on accepted steps {:.4g} N/s at {}, {:.4g} N/s at {} ({}); on the grid {:.4g} "
                       "and {:.4g} N/s ({}).",
                       integ, loose.tv_steps[k], setting_label(loose.setting), tight.tv_steps[k],
                       setting_label(tight.setting), percent(relative(loose.tv_steps[k], tight.tv_steps[k])),
                       loose.tv_grid[k], tight.tv_grid[k], percent(relative(loose.tv_grid[k], tight.tv_grid[k])));
    {
      // Every run against this integrator's tightest run: the largest deviation of either
      // figure, and the run that shows it, for runs that see more variation (or less on the
      // grid too: integrator-induced) and for runs that see less on their steps only while
      // the grid agrees (under-resolved by sparse steps).
      double dev_steps = 0.0, dev_grid = 0.0, worst_induced = 0.0, worst_sparse = 0.0;
      const Summary* induced = nullptr;
      const Summary* sparse = nullptr;
      for (const std::size_t i : sweep) {
        const Summary& s = d.summaries[i];
        const double r_steps = relative(s.tv_steps[k], tight.tv_steps[k]);
        const double r_grid = relative(s.tv_grid[k], tight.tv_grid[k]);
        dev_steps = std::max(dev_steps, std::abs(r_steps));
        dev_grid = std::max(dev_grid, std::abs(r_grid));
        const double dev = std::max(std::abs(r_steps), std::abs(r_grid));
        if (dev <= kAgreementShare) continue;
        const bool under_resolved_only = r_steps < 0.0 && std::abs(r_grid) <= kAgreementShare;
        if (under_resolved_only && dev > worst_sparse) {
          worst_sparse = dev;
          sparse = &s;
        } else if (!under_resolved_only && dev > worst_induced) {
          worst_induced = dev;
          induced = &s;
        }
      }
      auto against_tight = [&](const Summary& s) {
        return fmt::format(" At {} it is {} on accepted steps and {} on the grid against the tightest ({} steps "
                           "against {}{}): ",
                           setting_label(s.setting), percent(relative(s.tv_steps[k], tight.tv_steps[k])),
                           percent(relative(s.tv_grid[k], tight.tv_grid[k])), s.stats.steps, tight.stats.steps,
                           d.event ? fmt::format(", {} events against {}", event_count(s), event_count(tight)) : "");
      };
      if (!induced && !sparse) {
        unchanged.push_back(integ);
        out += fmt::format(
            " Every run is within {:.1f}% (steps) and {:.1f}% (grid) of the tightest: not changed by {} (below "
            "{:.0f}%), a property of the controller.",
            100.0 * dev_steps, 100.0 * dev_grid, integ, pct);
      }
      if (induced) {
        dependent.push_back(integ);
        out += against_tight(*induced) +
               fmt::format("integrator-induced, the chattering figure depends on the {} by more than {:.0f}%.",
                           fixed_step ? "step" : "tolerance", pct);
      }
      if (sparse) {
        under_resolved.push_back(integ);
        out += against_tight(*sparse) +
               fmt::format("the grid agrees within {:.0f}%, so the sparse steps under-resolve U2 (a sum over fewer "
                           "samples of a signal is smaller) rather than show less chattering.",
                           pct);
      }
      if (sweep.size() >= 3) {
        const Summary& second = d.summaries[sweep[sweep.size() - 2]];
        out += fmt::format(" The two tightest runs differ by {:.2f}% (steps).",
                           100.0 * std::abs(relative(second.tv_steps[k], tight.tv_steps[k])));
      }
    }
    out += fmt::format(" State error (angles, positions) {} -> {}", num(loose.max_error_angles_positions),
                       num(tight.max_error_angles_positions));
    if (fixed_step && !d.event) {
      std::vector<double> steps, errors;
      for (const std::size_t i : sweep) {
        steps.push_back(d.summaries[i].setting.h);
        errors.push_back(d.summaries[i].max_error_angles_positions);
      }
      std::vector<std::string> orders;
      for (const double order : successive_orders(steps, errors)) orders.push_back(fmt::format("{:.2f}", order));
      if (!orders.empty())
        out += fmt::format(", measured order between successive h {} (the method's order is {})", fmt::join(orders, ", "), integrator_info(integ).order);
    }
    out += fmt::format(".{}\n", failed_text);
  }

  // The tightest runs against each other and against the reference.
  if (tightest.size() >= 2) {
    double spread = 0.0, to_ref_min = std::numeric_limits<double>::infinity(), to_ref_max = 0.0;
    double tv_min = ref.tv_steps[k], tv_max = ref.tv_steps[k];
    long ev_min = std::numeric_limits<long>::max(), ev_max = 0;
    std::vector<std::string> labels;
    for (std::size_t a = 0; a < tightest.size(); ++a) {
      const Summary& sa = d.summaries[tightest[a]];
      labels.push_back(fmt::format("{} {:.4g}", sa.name, sa.tv_steps[k]));
      tv_min = std::min(tv_min, sa.tv_steps[k]);
      tv_max = std::max(tv_max, sa.tv_steps[k]);
      ev_min = std::min(ev_min, event_count(sa));
      ev_max = std::max(ev_max, event_count(sa));
      to_ref_min = std::min(to_ref_min, sa.max_error_angles_positions);
      to_ref_max = std::max(to_ref_max, sa.max_error_angles_positions);
      for (std::size_t b = a + 1; b < tightest.size(); ++b)
        spread = std::max(spread, angles_positions_distance(d.runs[tightest[a]], d.runs[tightest[b]],
                                                            ref.accuracy_window));
    }
    out += fmt::format(
        "Tightest runs: TV of U2 on accepted steps {} N/s, reference {:.4g}: spread {:.1f}% of the reference{}.",
        fmt::join(labels, ", "), ref.tv_steps[k], 100.0 * (tv_max - tv_min) / ref.tv_steps[k],
        d.event ? fmt::format(" (events: {} .. {}, reference {})", ev_min, ev_max, event_count(ref)) : "");
    out += fmt::format(
        " Their states agree with each other to {:.2e} and with the reference to {:.2e} .. {:.2e} (angles, positions, "
        "on [{:g}, {:g}] s).",
        spread, to_ref_min, to_ref_max, ref.accuracy_window.t_a, ref.accuracy_window.t_b);
    result.reference_outlier = to_ref_min > 10.0 * spread && to_ref_min > 1e-6;
    if (result.reference_outlier)
      out += fmt::format(
          " The reference is the outlier{}: the error columns measure the distance to its trajectory, not the "
          "integrators' error (--reference-rtol chooses another reference).",
          d.event ? " (a different decision at a grazing point, docs/model.md §11)" : "");
    out += "\n";
  }

  if (!d.event) {
    const RotorClampUse clamp = rotor_clamp_use(d.reference_run, d.reference_scenario);
    if (clamp.steps > 0)
      out += fmt::format(
          "The reference clamps a rotor's squared speed at 0 (docs/model.md §3.2) on {} accepted steps in {} interval{} (first at "
          "t = {:.3f} s): there Om_i = sqrt(max(Om_i^2, 0)) is not differentiable, so the closed loop is not smooth "
          "and the methods need not show their nominal orders.\n",
          clamp.steps, clamp.intervals, clamp.intervals > 1 ? "s" : "", clamp.first_t);
  } else {
    out += fmt::format(
        "Event mode: states are compared over [0, {:g}] s; the RMS position tracking error of every finished "
        "run is within {:.1f}% of the reference's.\n",
        ref.accuracy_window.t_b, 100.0 * worst_tracking);
  }
  auto list = [](const std::vector<std::string>& v) { return fmt::format("{}", fmt::join(v, ", ")); };
  out += "Overall:";
  if (!unchanged.empty())
    out += fmt::format(" {} leave{} the chattering figure unchanged (within {:.0f}%) over the sweep: what {} show{} is "
                       "the controller's.",
                       list(unchanged), unchanged.size() == 1 ? "s" : "", pct, unchanged.size() == 1 ? "it" : "they",
                       unchanged.size() == 1 ? "s" : "");
  if (!under_resolved.empty())
    out += fmt::format(" {} under-resolve{} it on sparse steps at the loose end.", list(under_resolved),
                       under_resolved.size() == 1 ? "s" : "");
  if (!dependent.empty())
    out += fmt::format(" With {} it changes by more than {:.0f}% over the sweep: integrator-induced.", list(dependent),
                       pct);
  if (!single.empty()) out += fmt::format(" {}: one setting only, no conclusion.", list(single));
  if (!no_run.empty()) out += fmt::format(" {}: no finished run.", list(no_run));
  out += "\n";
  if (any_failed) out += "Some runs did not finish: their rows show the status.\n";
  return result;
}

}  // namespace quadsim::study
