#include "common/iti/schema.h"

#include <algorithm>
#include <numeric>
#include <set>

#include "absl/strings/str_cat.h"

namespace oldex::iti {

std::optional<std::uint32_t> Attribute::SymbolIndex(std::string_view symbol) const {
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    if (symbols[i] == symbol) return static_cast<std::uint32_t>(i);
  }
  return std::nullopt;
}

Schema::Schema(std::vector<Attribute> attributes, std::vector<std::string> classes)
    : attributes_(std::move(attributes)), classes_(std::move(classes)) {
  by_name_.resize(attributes_.size());
  std::iota(by_name_.begin(), by_name_.end(), 0);
  std::sort(by_name_.begin(), by_name_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return attributes_[a].name < attributes_[b].name;
  });
}

std::optional<std::size_t> Schema::AttributeIndex(std::string_view name) const {
  for (std::size_t i = 0; i < attributes_.size(); ++i) {
    if (attributes_[i].name == name) return i;
  }
  return std::nullopt;
}

std::optional<ClassId> Schema::ClassIndex(std::string_view name) const {
  for (std::size_t i = 0; i < classes_.size(); ++i) {
    if (classes_[i] == name) return static_cast<ClassId>(i);
  }
  return std::nullopt;
}

absl::Status Schema::Validate() const {
  if (classes_.empty()) return absl::InvalidArgumentError("schema has no classes");
  std::set<std::string_view> seen;
  for (const Attribute& a : attributes_) {
    if (a.name.empty()) return absl::InvalidArgumentError("attribute with an empty name");
    if (!seen.insert(a.name).second) {
      return absl::InvalidArgumentError(absl::StrCat("duplicate attribute name '", a.name, "'"));
    }
  }
  std::set<std::string_view> class_seen;
  for (const std::string& c : classes_) {
    if (c.empty()) return absl::InvalidArgumentError("class with an empty name");
    if (!class_seen.insert(c).second) {
      return absl::InvalidArgumentError(absl::StrCat("duplicate class name '", c, "'"));
    }
  }
  return absl::OkStatus();
}

ClassId Schema::AddClass(std::string name) {
  classes_.push_back(std::move(name));
  return static_cast<ClassId>(classes_.size() - 1);
}

std::uint32_t Schema::AddSymbol(std::size_t attribute, std::string symbol) {
  attributes_[attribute].symbols.push_back(std::move(symbol));
  return static_cast<std::uint32_t>(attributes_[attribute].symbols.size() - 1);
}

absl::Status ValidateInstance(const Schema& schema, const Instance& x, bool need_label) {
  if (x.values.size() != schema.num_attributes()) {
    return absl::InvalidArgumentError(absl::StrCat("instance has ", x.values.size(),
                                                   " values; the schema has ",
                                                   schema.num_attributes(), " attributes"));
  }
  if (need_label && x.label >= schema.num_classes()) {
    return absl::InvalidArgumentError(absl::StrCat("class index ", x.label, " is out of range"));
  }
  for (std::size_t i = 0; i < x.values.size(); ++i) {
    const double v = x.values[i];
    if (IsMissing(v)) continue;
    const Attribute& a = schema.attributes()[i];
    if (!std::isfinite(v)) {
      return absl::InvalidArgumentError(absl::StrCat("attribute '", a.name, "' is infinite"));
    }
    if (a.kind == AttributeKind::kSymbolic &&
        (v < 0 || v != std::floor(v) || v >= static_cast<double>(a.symbols.size()))) {
      return absl::InvalidArgumentError(
          absl::StrCat("attribute '", a.name, "' has no symbol number ", v));
    }
  }
  return absl::OkStatus();
}

}  // namespace oldex::iti
