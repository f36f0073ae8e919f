// schema.h — what ITI's instances look like: named numeric or symbolic attributes and a
// list of class names.
//
//   Schema schema({Attribute::Numeric("glucose"), Attribute::Symbolic("colour", {"red"})},
//                 {"yes", "no"});
//   Instance x{{127.0, 0}, schema.ClassIndex("yes").value()};
//
// Values are doubles.  A symbolic value is the index of its symbol in Attribute::symbols.
// kMissing (a quiet NaN) marks a missing value; IsMissing() tests for it.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"

namespace oldex::iti {

using ClassId = std::uint32_t;

inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();
inline bool IsMissing(double v) { return std::isnan(v); }

enum class AttributeKind { kNumeric, kSymbolic };

// Attribute is one named column of the data.
struct Attribute {
  std::string name;
  AttributeKind kind = AttributeKind::kNumeric;
  std::vector<std::string> symbols;  // kSymbolic only; the value i means symbols[i]

  static Attribute Numeric(std::string name) {
    return {std::move(name), AttributeKind::kNumeric, {}};
  }
  static Attribute Symbolic(std::string name, std::vector<std::string> symbols) {
    return {std::move(name), AttributeKind::kSymbolic, std::move(symbols)};
  }
  // SymbolIndex returns the index of `symbol`, if the attribute has it.
  std::optional<std::uint32_t> SymbolIndex(std::string_view symbol) const;
  bool operator==(const Attribute&) const = default;
};

// Schema is the ordered attribute list and the class list.  Class order is significant: it is
// the order the KS metric's stable sort keeps for ties (docs/iti.md#the-rules).
class Schema {
 public:
  Schema() = default;
  Schema(std::vector<Attribute> attributes, std::vector<std::string> classes);

  const std::vector<Attribute>& attributes() const { return attributes_; }
  // by_name lists the attributes' indices in name order, so that a reader of name-ordered
  // values (a context::Example) matches them to the attributes in one walk.
  const std::vector<std::uint32_t>& by_name() const { return by_name_; }
  const std::vector<std::string>& classes() const { return classes_; }
  std::size_t num_attributes() const { return attributes_.size(); }
  std::size_t num_classes() const { return classes_.size(); }

  std::optional<std::size_t> AttributeIndex(std::string_view name) const;
  std::optional<ClassId> ClassIndex(std::string_view name) const;

  // Validate checks names are non-empty and unique, and that there is at least one class.
  absl::Status Validate() const;

  // AddClass appends a class name (used by readers that discover classes as they go).
  ClassId AddClass(std::string name);
  // AddSymbol appends a symbol to a symbolic attribute and returns its index.
  std::uint32_t AddSymbol(std::size_t attribute, std::string symbol);

  bool operator==(const Schema&) const = default;

 private:
  std::vector<Attribute> attributes_;
  std::vector<std::string> classes_;
  std::vector<std::uint32_t> by_name_;  // derived from attributes_
};

// Instance is one labelled example: values parallel to Schema::attributes().
struct Instance {
  std::vector<double> values;
  ClassId label = 0;
};

// ValidateInstance checks `x` against `schema`: value count, finite or missing numeric values,
// symbolic values that name a symbol, a label that names a class.
absl::Status ValidateInstance(const Schema& schema, const Instance& x, bool need_label = true);

}  // namespace oldex::iti
