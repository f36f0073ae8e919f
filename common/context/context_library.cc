#include "common/context/context_library.h"

#include <algorithm>
#include <cassert>

namespace oldex::context {

ContextLibrary::ContextLibrary(std::size_t per_configuration)
    : per_configuration_(std::max<std::size_t>(per_configuration, 1)) {}

std::optional<int> ContextLibrary::Find(const Configuration& configuration) const {
  auto it = by_configuration_.find(configuration);
  if (it == by_configuration_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

const std::vector<int>& ContextLibrary::Contexts(const Configuration& configuration) const {
  static const std::vector<int> kNone;
  auto it = by_configuration_.find(configuration);
  return it == by_configuration_.end() ? kNone : it->second;
}

void ContextLibrary::Store(const Configuration& configuration, int context, iti::Inducer model) {
  std::vector<int>& used = by_configuration_[configuration];
  used.erase(std::remove(used.begin(), used.end(), context), used.end());
  used.push_back(context);
  models_.insert_or_assign(context, std::move(model));
  while (used.size() > per_configuration_) {
    models_.erase(used.front());
    used.erase(used.begin());
  }
}

void ContextLibrary::Touch(const Configuration& configuration, int context) {
  std::vector<int>& used = by_configuration_[configuration];
  auto it = std::find(used.begin(), used.end(), context);
  assert(it != used.end());
  used.erase(it);
  used.push_back(context);
}

iti::Inducer& ContextLibrary::Model(int context) {
  auto it = models_.find(context);
  assert(it != models_.end());
  return it->second;
}

const iti::Inducer& ContextLibrary::Model(int context) const {
  auto it = models_.find(context);
  assert(it != models_.end());
  return it->second;
}

}  // namespace oldex::context
