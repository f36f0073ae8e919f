// split.h (internal) — choosing the test at a node: the metrics and the search over cut
// points.  The rules (candidate cuts, KS superclasses, merit rounding, ties) are ITI 3.10's as
// written down in docs/iti.md#the-rules, which also says where we had to choose.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/iti/tree.h"
#include "common/iti/value_counts.h"

namespace oldex::iti::internal {

// kMeritScale: merits are compared after rounding to 1e-5, as ITI 3.10 does.
inline constexpr double kMeritScale = 1e5;
std::int64_t RoundMerit(double merit);

// KsDistance is ITI's Kolmogorov–Smirnov distance of `x` against the totals `t`, over the
// classes listed in `present` (those with t > 0), by the two-superclass rule.
double KsDistance(const std::uint32_t* x, const std::uint32_t* t, std::span<const ClassId> present);

// KsComplement is KsDistance(t - n, t, present) for a sparse n: `n_classes` lists the classes
// with n > 0, in class order.  Every other class has p = 1 exactly and leads the order, so only
// the listed classes are sorted; the result is bit-identical to KsDistance().
double KsComplement(const std::uint32_t* n, const std::uint32_t* t,
                    std::span<const ClassId> present, std::span<const ClassId> n_classes);

// KsGrowing is KsDistance(x, t, present) for an x that only grows, kept up to date as it does.
// The classes are kept ordered by (p descending, class ascending), the very order KsDistance()'s
// stable sort gives, so Value() is bit-identical to KsDistance() at every step.  Add() moves the
// class whose p rose forward to its place (p only rises, so nothing else moves), which keeps
// Spread() (asked at every boundary) a subtraction and Value() (asked at few) one pass.
// Reset() starts again for other counts and keeps the buffers.
class KsGrowing {
 public:
  KsGrowing() = default;
  KsGrowing(const std::uint32_t* x, const std::uint32_t* t, std::span<const ClassId> present) {
    Reset(x, t, present);
  }
  void Reset(const std::uint32_t* x, const std::uint32_t* t, std::span<const ClassId> present);
  // Add adds n to x[c].  REQUIRES: t[c] > 0.
  void Add(ClassId c, std::uint32_t n);
  double Value() const;
  // Spread is the largest minus the smallest fraction x[c]/t[c]: an O(1) upper bound of
  // Value(), since each superclass's fraction is a weighted mean of its classes' fractions.
  double Spread() const { return order_.size() < 2 ? 0 : order_.front().p - order_.back().p; }

 private:
  struct Ranked {
    double p;  // x[cls] / t[cls]
    ClassId cls;
  };
  static bool Before(const Ranked& a, const Ranked& b) {
    return a.p > b.p || (a.p == b.p && a.cls < b.cls);
  }

  const std::uint32_t* t_ = nullptr;
  std::vector<std::uint32_t> x_;  // by class
  std::vector<std::size_t> at_;   // by class: its place in order_
  std::vector<Ranked> order_;     // the present classes by Before
};

// Entropy of a count vector, in bits.
double Entropy(const std::uint32_t* x, std::size_t k);

// AttributeView is what the search needs to know of one attribute slot.
struct AttributeView {
  std::uint32_t slot;
  const std::string* name;
  AttributeKind kind;
  NumericCounts* numeric;                          // kNumeric: the search may sort its tails
  const SymbolicCounts* symbolic;                  // kSymbolic
  const std::vector<std::uint32_t>* symbol_order;  // kSymbolic: symbols by name
};

struct SearchOptions {
  Metric metric = Metric::kKs;
  // prune lets the KS search skip runs of chunks, chunks and boundaries whose merit bound
  // cannot reach the best found; it never changes the result (tests check this) and is only
  // off for them.  Without it every boundary's merit is still computed, and compared with the
  // best before it is rounded (exact either way).
  bool prune = true;
};

// IsPure is ITI's stopping rule: the second-largest class count is below 1.
bool IsPure(std::span<const std::uint32_t> counts);

// BestTest returns the best test for a node with class totals `totals` over `attributes`,
// or nothing when the node is pure or no test has merit > 0.  Ties: greater rounded merit,
// then the lexicographically smaller attribute name, then the lower cut (or the symbol whose
// name sorts first).
// `hint` (optional) is a test likely to be near the best, e.g. the one installed before the
// node's counts changed; it only orders the search and never changes its result.
// The search sorts the unsorted tails of the numeric counts' chunks it reads
// (NumericCounts::SortChunk), which changes nothing they count.
std::optional<Test> BestTest(std::span<const std::uint32_t> totals,
                             std::span<const AttributeView> attributes,
                             const SearchOptions& options, const Test* hint = nullptr);

}  // namespace oldex::iti::internal
