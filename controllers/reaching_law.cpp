#include "quadsim/controllers/reaching_law.hpp"

#include <stdexcept>

#include "quadsim/controllers/reaching_laws/builtin.hpp"

namespace quadsim {
namespace {

template <class... Laws>
void add_builtin(ReachingLawRegistry& r, ReachingLawList<Laws...>) {
  (r.add(reaching_law_info_of<Laws>()), ...);
}

}  // namespace

ReachingLawRegistry::ReachingLawRegistry() = default;

ReachingLaw ReachingLawRegistry::add(ReachingLawInfo info) {
  const bool ok = !info.name.empty() && info.name.front() >= 'a' && info.name.front() <= 'z' &&
                  info.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos;
  if (!ok) throw std::invalid_argument("reaching law name '" + info.name + "': expected a lower-case identifier");
  if (!info.prepare || !info.rates || !info.gain)
    throw std::invalid_argument("reaching law " + info.name + ": prepare, rates and gain must all be given");
  const std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& law : laws_)
    if (law->name == info.name) throw std::invalid_argument("reaching law " + info.name + " is registered already");
  laws_.push_back(std::make_unique<const ReachingLawInfo>(std::move(info)));
  return static_cast<ReachingLaw>(laws_.size() - 1);
}

const ReachingLawInfo* ReachingLawRegistry::find(ReachingLaw law) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto i = static_cast<std::size_t>(law);
  return i < laws_.size() ? laws_[i].get() : nullptr;
}

std::optional<ReachingLaw> ReachingLawRegistry::find(std::string_view name) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < laws_.size(); ++i)
    if (laws_[i]->name == name) return static_cast<ReachingLaw>(i);
  return std::nullopt;
}

std::vector<std::string> ReachingLawRegistry::names() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& law : laws_) out.push_back(law->name);
  return out;
}

std::size_t ReachingLawRegistry::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return laws_.size();
}

ReachingLawRegistry& reaching_law_registry() {
  static ReachingLawRegistry& registry = *[] {
    auto* r = new ReachingLawRegistry;  // never destroyed: runs may outlive static destruction
    add_builtin(*r, BuiltinReachingLaws{});
    return r;
  }();
  return registry;
}

const ReachingLawInfo& reaching_law_info(ReachingLaw law) {
  if (const ReachingLawInfo* info = reaching_law_registry().find(law)) return *info;
  throw std::invalid_argument("reaching law " + std::to_string(static_cast<int>(law)) + ": not in the registry");
}

std::string_view reaching_law_name(ReachingLaw law) { return reaching_law_info(law).name; }

}  // namespace quadsim
