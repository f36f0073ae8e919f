// context_library.h — the stored context models, keyed by configuration (paper §3.3.3): when a
// configuration comes back, its model is found here and training continues on it; when a drift
// is declared by evidence (delimiter.h), the stored models of the configuration are the
// candidates for re-use.
//
// A configuration is the sorted list of sources (joints) a robot delivers data for.  The
// library holds, per configuration, the models of up to `per_configuration` contexts, in the
// order they were last used; storing one more releases the least recently used.  With one per
// configuration (the paper's library) a context superseded by a drift context of the same
// configuration keeps only its final tree (in the Delimiter's history), not its model.
//
// Thread safety: none (one Delimiter, one thread).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/iti/inducer.h"

namespace oldex::context {

using Configuration = std::vector<std::string>;  // sorted source names

class ContextLibrary {
 public:
  // REQUIRES: per_configuration >= 1.
  explicit ContextLibrary(std::size_t per_configuration = 1);

  // Find returns the most recently used context stored for `configuration`, if any.
  std::optional<int> Find(const Configuration& configuration) const;
  // Contexts lists the contexts stored for `configuration`, least recently used first.
  const std::vector<int>& Contexts(const Configuration& configuration) const;
  // Store makes `context` the most recently used of `configuration`, with its model; past
  // `per_configuration`, the least recently used context's model is released.
  void Store(const Configuration& configuration, int context, iti::Inducer model);
  // Touch makes a stored context the most recently used of its configuration.
  // REQUIRES: Contexts(configuration) holds `context`.
  void Touch(const Configuration& configuration, int context);
  // Model returns the model of a stored context.  REQUIRES: `context` is stored.
  iti::Inducer& Model(int context);
  const iti::Inducer& Model(int context) const;
  // entries: configuration -> its stored contexts, least recently used first.
  const std::map<Configuration, std::vector<int>>& entries() const { return by_configuration_; }
  std::size_t size() const { return models_.size(); }
  std::size_t per_configuration() const { return per_configuration_; }

 private:
  std::size_t per_configuration_;
  std::map<Configuration, std::vector<int>> by_configuration_;
  std::map<int, iti::Inducer> models_;
};

}  // namespace oldex::context
