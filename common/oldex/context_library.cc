#include "common/oldex/context_library.h"

#include <cassert>

namespace oldex::context {

std::optional<int> ContextLibrary::Find(const Configuration& configuration) const {
  auto it = by_configuration_.find(configuration);
  if (it == by_configuration_.end()) return std::nullopt;
  return it->second;
}

void ContextLibrary::Store(const Configuration& configuration, int context, iti::Inducer model) {
  auto it = by_configuration_.find(configuration);
  if (it != by_configuration_.end() && it->second != context) models_.erase(it->second);
  by_configuration_[configuration] = context;
  models_.insert_or_assign(context, std::move(model));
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
