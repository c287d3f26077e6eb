#include "quadsim/engine/switched/switched_system.hpp"

#include <algorithm>
#include <atomic>

namespace quadsim {

namespace {

class PlainPoint final : public SwitchedSystem::Point {
 public:
  PlainPoint(const SwitchedSystem& system, double t, std::span<const double> x)
      : system_(system), system_id_(system.id()), t_(t), x_(x) {}
  void rhs(std::span<const double> sw, std::span<double> dxdt) override { system_.rhs(t_, x_, sw, dxdt); }
  void surface_rates(std::span<const double> dxdt, std::span<double> S_dot) override {
    system_.surface_rates(t_, x_, dxdt, S_dot);
  }
  bool move_to(const SwitchedSystem& system, double t, std::span<const double> x) override {
    if (system.id() != system_id_) return false;
    t_ = t;
    x_ = x;
    return true;
  }

 private:
  const SwitchedSystem& system_;
  std::uint64_t system_id_;
  double t_;
  std::span<const double> x_;
};

}  // namespace

std::uint64_t SwitchedSystem::next_id() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

std::unique_ptr<SwitchedSystem::Point> SwitchedSystem::point(double t, std::span<const double> x) const {
  return std::make_unique<PlainPoint>(*this, t, x);
}

bool SwitchMode::any_sliding() const { return std::find(sliding.begin(), sliding.end(), true) != sliding.end(); }

bool SwitchMode::any_second_order() const {
  return std::find(second_order.begin(), second_order.end(), true) != second_order.end();
}

std::vector<double> SwitchMode::fixed_switch_values() const { return {sigma.begin(), sigma.end()}; }

}  // namespace quadsim
