// context_library.h — the stored context models, keyed by configuration (paper §3.3.3): when a
// configuration comes back, its model is found here and training continues on it.
//
// A configuration is the sorted list of sources (joints) a robot delivers data for.  The
// library holds, per configuration, the newest context opened for it and that context's ITI
// model; a context superseded by a drift context of the same configuration keeps only its final
// tree (in the Delimiter's history), not its model.
//
// Thread safety: none (one Delimiter, one thread).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/iti/inducer.h"

namespace oldex::context {

using Configuration = std::vector<std::string>;  // sorted source names

class ContextLibrary {
 public:
  // Find returns the context stored for `configuration`, if any.
  std::optional<int> Find(const Configuration& configuration) const;
  // Store makes `context` the one for `configuration`, with its model; a model stored before for
  // that configuration is released.
  void Store(const Configuration& configuration, int context, iti::Inducer model);
  // Model returns the model of a stored context.  REQUIRES: Find() returned `context`.
  iti::Inducer& Model(int context);
  const iti::Inducer& Model(int context) const;
  // entries: configuration -> the context stored for it.
  const std::map<Configuration, int>& entries() const { return by_configuration_; }
  std::size_t size() const { return models_.size(); }

 private:
  std::map<Configuration, int> by_configuration_;
  std::map<int, iti::Inducer> models_;
};

}  // namespace oldex::context
