#include "common/iti/split.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace oldex::iti::internal {

std::int64_t RoundMerit(double merit) { return std::llround(merit * kMeritScale); }

namespace {

// SuperclassDistance finishes KsDistance() for m classes already in (p desc, class asc) order:
// `p(k)` and `cls(k)` give the k-th class's fraction and id.  Superclass A is every class up to
// the last gap that reaches the running maximum; B is the rest.
template <typename P, typename Cls>
double SuperclassDistance(std::size_t m, const P& p, const Cls& cls, const std::uint32_t* x,
                          const std::uint32_t* t) {
  double max_gap = -1;
  std::size_t last_of_a = 0;
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const double gap = p(k) - p(k + 1);
    if (gap >= max_gap) {
      max_gap = gap;
      last_of_a = k;
    }
  }
  std::uint64_t xa = 0, ta = 0, xb = 0, tb = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const ClassId c = cls(k);
    if (k <= last_of_a) {
      xa += x[c], ta += t[c];
    } else {
      xb += x[c], tb += t[c];
    }
  }
  return std::fabs(static_cast<double>(xa) / static_cast<double>(ta) -
                   static_cast<double>(xb) / static_cast<double>(tb));
}

double KsOfOrder(std::span<const std::pair<double, ClassId>> order, const std::uint32_t* x,
                 const std::uint32_t* t) {
  return SuperclassDistance(
      order.size(), [&](std::size_t k) { return order[k].first; },
      [&](std::size_t k) { return order[k].second; }, x, t);
}

}  // namespace

double KsDistance(const std::uint32_t* x, const std::uint32_t* t,
                  std::span<const ClassId> present) {
  const std::size_t m = present.size();
  if (m < 2) return 0;
  // Classes ordered by p = x/t descending; insertion sort keeps it stable (ties: class order).
  thread_local std::vector<std::pair<double, ClassId>> order;
  order.clear();
  for (ClassId c : present) {
    const double p = static_cast<double>(x[c]) / static_cast<double>(t[c]);
    std::size_t i = order.size();
    order.emplace_back(p, c);
    while (i > 0 && order[i - 1].first < p) {
      order[i] = order[i - 1];
      --i;
    }
    order[i] = {p, c};
  }
  return KsOfOrder(order, x, t);
}

double KsComplement(const std::uint32_t* n, const std::uint32_t* t,
                    std::span<const ClassId> present, std::span<const ClassId> n_classes) {
  if (present.size() < 2) return 0;
  thread_local std::vector<std::pair<double, ClassId>> order;
  thread_local std::vector<std::uint32_t> x;
  order.clear();
  x.resize(std::max<std::size_t>(x.size(), present.back() + 1));
  std::size_t next = 0;  // walks n_classes alongside present (both in class order)
  for (ClassId c : present) {
    x[c] = t[c];
    if (next < n_classes.size() && n_classes[next] == c) {
      ++next;
      continue;
    }
    order.emplace_back(1.0, c);  // t_c / t_c is exactly 1
  }
  const std::size_t ones = order.size();
  for (ClassId c : n_classes) {
    x[c] = t[c] - n[c];
    const double p = static_cast<double>(x[c]) / static_cast<double>(t[c]);
    std::size_t i = order.size();
    order.emplace_back(p, c);
    while (i > ones && order[i - 1].first < p) {
      order[i] = order[i - 1];
      --i;
    }
    order[i] = {p, c};
  }
  return KsOfOrder(order, x.data(), t);
}

void KsGrowing::Reset(const std::uint32_t* x, const std::uint32_t* t,
                      std::span<const ClassId> present) {
  t_ = t;
  std::size_t k = 0;
  for (ClassId c : present) k = std::max<std::size_t>(k, c + 1);
  x_.assign(k, 0);
  at_.assign(k, 0);
  order_.clear();
  for (ClassId c : present) {
    x_[c] = x[c];
    order_.push_back({static_cast<double>(x[c]) / static_cast<double>(t[c]), c});
  }
  std::sort(order_.begin(), order_.end(), Before);
  for (std::size_t i = 0; i < order_.size(); ++i) at_[order_[i].cls] = i;
}

void KsGrowing::Add(ClassId c, std::uint32_t n) {
  x_[c] += n;
  std::size_t i = at_[c];
  const Ranked moved{static_cast<double>(x_[c]) / static_cast<double>(t_[c]), c};
  // p only rises: the class moves forward past the classes it now ranks before, usually none
  // or one, and every class behind it stays behind.
  for (; i > 0 && Before(moved, order_[i - 1]); --i) {
    order_[i] = order_[i - 1];
    at_[order_[i].cls] = i;
  }
  order_[i] = moved;
  at_[c] = i;
}

double KsGrowing::Value() const {
  if (order_.size() < 2) return 0;
  return SuperclassDistance(
      order_.size(), [&](std::size_t k) { return order_[k].p; },
      [&](std::size_t k) { return order_[k].cls; }, x_.data(), t_);
}

double Entropy(const std::uint32_t* x, std::size_t k) {
  std::uint64_t n = 0;
  for (std::size_t c = 0; c < k; ++c) n += x[c];
  if (n == 0) return 0;
  double h = 0;
  for (std::size_t c = 0; c < k; ++c) {
    if (x[c] == 0) continue;
    const double p = static_cast<double>(x[c]) / static_cast<double>(n);
    h -= p * std::log2(p);
  }
  return h;
}

bool IsPure(std::span<const std::uint32_t> counts) {
  std::size_t nonzero = 0;
  for (std::uint32_t c : counts) nonzero += c > 0;
  return nonzero < 2;
}

namespace {

// Candidate is a possible test and its rounded merit; Better() is the total order of ties.
struct Candidate {
  Test test;
  std::int64_t rounded = 0;
  const std::string* name = nullptr;
  // Position within the attribute: cut order (the chunk's index in the high 32 bits, the place
  // in the chunk in the low ones), or symbol name order.
  std::uint64_t rank = 0;
};

// CannotReach: a merit bound that rounds strictly below the best rounded merit found cannot
// give the best test, not even a tie (which the name and cut order settle).  The margin covers
// the bound's own rounding error, which is far below 1e-11.
bool CannotReach(double bound, std::int64_t best_rounded) {
  return bound * kMeritScale + 1e-6 < static_cast<double>(best_rounded) - 0.5;
}

bool Better(const Candidate& a, const Candidate& b) {
  if (a.rounded != b.rounded) return a.rounded > b.rounded;
  if (*a.name != *b.name) return *a.name < *b.name;
  return a.rank < b.rank;
}

// Scorer evaluates merits at one node.  For a numeric boundary at v(j) the KS metric looks at
// L (counts below v(j)) and G = T - N(v(j)) (docs/iti.md#the-rules: this, not T - L, is what the C
// program computes); the entropy metrics compare L with R = T - L.
class Scorer {
 public:
  Scorer(Metric metric, std::span<const std::uint32_t> totals) : metric_(metric), t_(totals) {
    for (std::size_t c = 0; c < t_.size(); ++c) {
      if (t_[c] > 0) present_.push_back(static_cast<ClassId>(c));
      total_ += t_[c];
    }
    right_.resize(t_.size());
    inv_t_.resize(t_.size());
    for (ClassId c : present_) inv_t_[c] = 1.0 / static_cast<double>(t_[c]);
    h_total_ = Entropy(t_.data(), t_.size());
  }

  Metric metric() const { return metric_; }
  std::span<const ClassId> present() const { return present_; }
  const std::uint32_t* totals() const { return t_.data(); }
  // 1/T_c for the present classes (0 for the others): for bounds only, which need not be
  // bit-exact (CannotReach() allows a margin).
  const double* inverse_totals() const { return inv_t_.data(); }

  // Numeric, entropy metrics: L below the boundary.
  double NumericMerit(const std::uint32_t* left) { return EntropyMerit(left); }

  // Numeric, KS: ks(G) for G = T - N(v(j)); `at` = N(v(j)), `at_classes` its classes.
  // With one class c at v(j), every other class has p = 1 and c is alone in superclass B, so
  // KsDistance() computes |1 - (T_c - N_c)/T_c|; this returns that same expression.
  double KsAtValue(const std::uint32_t* at, std::span<const ClassId> at_classes) {
    if (at_classes.size() == 1 && present_.size() >= 2) {
      const ClassId c = at_classes[0];
      return std::fabs(1.0 - static_cast<double>(t_[c] - at[c]) / static_cast<double>(t_[c]));
    }
    return KsComplement(at, t_.data(), present_, at_classes);
  }

  // A binary partition given by its left counts (symbolic tests).  With two classes a and b,
  // KsDistance(x) is |x_a/T_a - x_b/T_b|, computed here by the same operations.
  double PartitionMerit(const std::uint32_t* left) {
    if (metric_ == Metric::kKs && present_.size() == 2) {
      const ClassId a = present_[0], b = present_[1];
      const double ta = t_[a], tb = t_[b];
      return std::fabs(static_cast<double>(left[a]) / ta - static_cast<double>(left[b]) / tb) +
             std::fabs(static_cast<double>(t_[a] - left[a]) / ta -
                       static_cast<double>(t_[b] - left[b]) / tb);
    }
    if (metric_ == Metric::kKs) {
      for (ClassId c : present_) right_[c] = t_[c] - left[c];
      return KsDistance(left, t_.data(), present_) + KsDistance(right_.data(), t_.data(), present_);
    }
    return EntropyMerit(left);
  }

 private:
  double EntropyMerit(const std::uint32_t* left) {
    std::uint64_t nl = 0;
    for (ClassId c : present_) {
      right_[c] = t_[c] - left[c];
      nl += left[c];
    }
    const std::uint64_t nr = total_ - nl;
    if (nl == 0 || nr == 0) return 0;
    const double wl = static_cast<double>(nl) / static_cast<double>(total_);
    const double wr = static_cast<double>(nr) / static_cast<double>(total_);
    const double gain =
        h_total_ - wl * Entropy(left, t_.size()) - wr * Entropy(right_.data(), t_.size());
    if (metric_ == Metric::kGain) return gain;
    const double split_info = -wl * std::log2(wl) - wr * std::log2(wr);
    return split_info > 0 ? gain / split_info : 0;
  }

  Metric metric_;
  std::span<const std::uint32_t> t_;
  std::vector<ClassId> present_;
  std::vector<std::uint32_t> right_;
  std::vector<double> inv_t_;
  std::uint64_t total_ = 0;
  double h_total_ = 0;
};

// Bound on the KS merit of any boundary whose upper value v(j) lies in a chunk, given the
// counts `below` the chunk.  With p_c = L_c/T_c:
//  - ks(L) = wavg_A(p) - wavg_B(p) (T-weighted means) for a partition of *all* present classes,
//    so ks(L) <= M(p) = the largest such difference over partitions.  An optimal partition has
//    no class of B above a class of A (moving or swapping one would gain), so M(p) is reached
//    at a threshold of the p-sorted order: O(m log m) to compute.
//  - Across the chunk, p_c(j) lies in [lo_c, hi_c] (L only grows); every wavg difference is
//    linear in p with coefficients of total weight 2, so M(p(j)) <= M(hi) + max_c (hi_c - lo_c).
//  - ks(G) <= max_c N_c(v)/T_c (its p's are 1 - N_c/T_c).
// `inv_t` holds 1/T_c: the bound need not be bit-exact, the search allows a margin.
class KsChunkBound {
 public:
  KsChunkBound(std::span<const std::uint32_t> totals, std::span<const ClassId> present)
      : t_(totals), present_(present), inv_t_(totals.size(), 0) {
    for (ClassId c : present) {
      inv_t_[c] = 1.0 / static_cast<double>(totals[c]);
      weight_ += totals[c];
    }
  }

  // Simple is the max - min bound of chunk ci of `counts`; at least Tight().
  double Simple(const NumericCounts& counts, std::size_t ci, const std::uint32_t* below) const {
    const std::uint32_t* totals = counts.class_totals(ci);
    const std::uint32_t* max_at = counts.max_at_value(ci);
    double lo = std::numeric_limits<double>::infinity(), hi = 0, g = 0;
    for (ClassId k : present_) {
      const double b = below[k] * inv_t_[k];
      lo = std::min(lo, b);
      hi = std::max(hi, b + totals[k] * inv_t_[k]);
      g = std::max(g, max_at[k] * inv_t_[k]);
    }
    return (hi - lo) + g;
  }

  // Run is Simple() for chunks [first, first + n) of `counts` with `below` counts below the
  // first: at least Simple() of each of them (up to rounding, far inside CannotReach's margin),
  // at about half its cost per chunk (a sum and a max per class, no multiplication), so a run
  // that cannot reach the best is dropped whole.  Afterwards above() holds the counts below the
  // chunk after the run.
  double Run(const NumericCounts& counts, std::size_t first, std::size_t n,
             const std::uint32_t* below) {
    above_.assign(below, below + t_.size());
    max_at_.assign(t_.size(), 0);
    for (std::size_t ci = first; ci < first + n; ++ci) {
      const std::uint32_t* totals = counts.class_totals(ci);
      const std::uint32_t* max_at = counts.max_at_value(ci);
      for (ClassId k : present_) {
        above_[k] += totals[k];
        max_at_[k] = std::max(max_at_[k], max_at[k]);
      }
    }
    double lo = std::numeric_limits<double>::infinity(), hi = 0, g = 0;
    for (ClassId k : present_) {
      lo = std::min(lo, below[k] * inv_t_[k]);
      hi = std::max(hi, above_[k] * inv_t_[k]);
      g = std::max(g, max_at_[k] * inv_t_[k]);
    }
    return (hi - lo) + g;
  }

  const std::vector<std::uint32_t>& above() const { return above_; }

  // Tight is M(hi) + width + g as explained above, for chunk ci of `counts`.
  double Tight(const NumericCounts& counts, std::size_t ci, const std::uint32_t* below) {
    const std::uint32_t* totals = counts.class_totals(ci);
    const std::uint32_t* max_at = counts.max_at_value(ci);
    hi_.clear();
    double width = 0, g = 0, mass = 0;
    for (ClassId k : present_) {
      const double l = below[k] * inv_t_[k];
      const double h = (below[k] + totals[k]) * inv_t_[k];
      width = std::max(width, h - l);
      g = std::max(g, max_at[k] * inv_t_[k]);
      hi_.emplace_back(h, static_cast<double>(t_[k]));
      mass += h * t_[k];
    }
    std::sort(hi_.begin(), hi_.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    double best = 0, wa = 0, ma = 0;
    for (std::size_t i = 0; i + 1 < hi_.size(); ++i) {
      wa += hi_[i].second;
      ma += hi_[i].first * hi_[i].second;
      best = std::max(best, ma / wa - (mass - ma) / (weight_ - wa));
    }
    return best + width + g;
  }

 private:
  std::span<const std::uint32_t> t_;
  std::span<const ClassId> present_;
  std::vector<double> inv_t_;
  double weight_ = 0;
  std::vector<std::pair<double, double>> hi_;  // (hi_c, T_c)
  std::vector<std::uint32_t> above_, max_at_;  // Run()'s working space
};

// The value groups of a numeric attribute are scanned chunk by chunk.  A boundary belongs to
// the chunk holding its upper value; to score a chunk's first boundary the scan needs the
// previous chunk's last value and whether it held one class or several.
struct PrevValue {
  bool exists = false;
  double value = 0;
  bool single = false;
  ClassId cls = 0;
};

// LastValueIn: the last value of entries [from, end) (end > from), as the scan leaves it.
PrevValue LastValueIn(const ValueClassCount* e, std::size_t from, std::size_t end) {
  std::size_t first = end - 1;
  while (first > from && e[first - 1].value == e[end - 1].value) --first;
  return {true, e[end - 1].value, end - first == 1, e[first].cls};
}

// The scans bound blocks of about kScanBlock entries as a whole before scanning them, and pass
// over a block that cannot reach the best with its counts added (ScanTwoClassKs, ScanChunk).
// BlockEnd is where the block that starts at entry i ends: at the end of a value's entries,
// since a value's boundary is scored with all of them.
constexpr std::size_t kScanBlock = 16;
std::size_t BlockEnd(const ValueClassCount* e, std::size_t size, std::size_t i) {
  std::size_t end = std::min(size, i + kScanBlock);
  while (end < size && e[end].value == e[end - 1].value) ++end;
  return end;
}

// Offer makes the boundary between `prev` and `v` (the upper value, at place `rank` in the
// attribute: see Candidate) a candidate with `merit`, and the best if it is better.
void Offer(const AttributeView& a, double prev, double v, std::uint64_t rank, double merit,
           std::optional<Candidate>& best) {
  if (best && CannotReach(merit, best->rounded)) return;  // cheaper than rounding it
  const std::int64_t rounded = RoundMerit(merit);
  if (rounded <= 0) return;
  Candidate c;
  c.test.attribute = a.slot;
  c.test.kind = AttributeKind::kNumeric;
  // The midpoint — unless the values are adjacent doubles and it rounds down onto the lower
  // one, which would send both sides right (and grow the tree without end).  Where v - prev
  // overflows (values of opposite sign near the largest double) the midpoint is taken as
  // prev/2 + v/2, which cannot.  A cut at zero is +0 whichever zero the data had first, so the
  // cut does not depend on the order of the instances.
  c.test.cut = prev + (v - prev) / 2;
  if (std::isinf(c.test.cut) && !std::isinf(v)) c.test.cut = prev / 2 + v / 2;
  if (!(prev < c.test.cut)) c.test.cut = v;
  if (c.test.cut == 0) c.test.cut = 0.0;
  c.test.merit = merit;
  c.rounded = rounded;
  c.name = a.name;
  c.rank = rank;
  if (!best || Better(c, *best)) best = c;
}

// ScanTwoClassKs is ScanChunk for the KS metric at a node where exactly two classes a and b are
// present.  There each superclass is one class, so ks(L) = |L_a/T_a - L_b/T_b| and ks(G) =
// |(T_a - N_a)/T_a - (T_b - N_b)/T_b|, or |1 - (T_c - N_c)/T_c| when class c alone has the
// value: the expressions KsGrowing::Value() and Scorer::KsAtValue() evaluate for two classes,
// operation for operation, so the merits are bit-identical.  A boundary needs no bound of its
// own: with two classes Spread() = ks(L) is the merit itself, and a merit that cannot reach the
// best is no better than it.  With `prune`, a block of entries is passed over when no boundary
// in it can reach the best: there p_a = L_a/T_a and p_b = L_b/T_b lie between their values at
// the block's start and its end (L only grows), so |p_a - p_b| <= max(hi_a - lo_b, hi_b - lo_a),
// and ks(G) <= the chunk's largest N_c(v)/T_c (`max_at`, its max_at_value summary, an upper
// bound).
void ScanTwoClassKs(const NumericCounts::Chunk& chunk, const std::uint32_t* max_at,
                    std::vector<std::uint32_t>& left, PrevValue prev, const AttributeView& a,
                    std::uint64_t rank_base, Scorer& s, bool prune,
                    std::optional<Candidate>& best) {
  const ClassId ca = s.present()[0], cb = s.present()[1];
  const std::uint32_t ta = s.totals()[ca], tb = s.totals()[cb];
  const double da = ta, db = tb;
  std::uint32_t la = left[ca], lb = left[cb];
  // Locals, not the chunk's vector or `best`, in the loop: Offer() writes through a reference
  // the compiler cannot tell apart from the entries, which would reload them at every step.
  const ValueClassCount* e = chunk.entries.data();
  const std::size_t size = chunk.entries.size();
  std::int64_t best_rounded = best ? best->rounded : 0;
  const double ia = s.inverse_totals()[ca], ib = s.inverse_totals()[cb];
  const double g_chunk = std::max(max_at[ca] * ia, max_at[cb] * ib);
  std::size_t block_end = 0;  // the block being scanned ends here
  for (std::size_t i = 0; i < size;) {
    if (prune && best && i >= block_end) {
      block_end = BlockEnd(e, size, i);
      // Two sums without a branch or a chain through memory: all, and class a's.
      std::uint32_t all = 0, ba = 0;
      for (std::size_t k = i; k < block_end; ++k) {
        all += e[k].count;
        ba += e[k].cls == ca ? e[k].count : 0;
      }
      const std::uint32_t bb = all - ba;
      const double spread = std::max((la + ba) * ia - lb * ib, (lb + bb) * ib - la * ia);
      if (CannotReach(spread + g_chunk, best_rounded)) {
        la += ba;
        lb += bb;
        prev = LastValueIn(e, i, block_end);
        i = block_end;
        continue;
      }
    }
    const double v = e[i].value;
    const ClassId first = e[i].cls;
    std::uint32_t na = 0, nb = 0;
    std::size_t j = i;
    do {
      (e[j].cls == ca ? na : nb) += e[j].count;
    } while (++j < size && e[j].value == v);
    const bool single = j - i == 1;
    if (prev.exists && !(single && prev.single && prev.cls == first)) {
      const double ks_left = std::fabs(static_cast<double>(la) / da - static_cast<double>(lb) / db);
      double g;
      if (single) {
        const bool is_a = first == ca;
        const std::uint32_t t = is_a ? ta : tb, n = is_a ? na : nb;
        g = std::fabs(1.0 - static_cast<double>(t - n) / static_cast<double>(t));
      } else {
        g = std::fabs(static_cast<double>(ta - na) / da - static_cast<double>(tb - nb) / db);
      }
      const double merit = ks_left + g;
      if (!best || !CannotReach(merit, best_rounded)) {
        Offer(a, prev.value, v, rank_base + i, merit, best);
        if (best) best_rounded = best->rounded;
      }
    }
    la += na;
    lb += nb;
    prev = {true, v, single, first};
    i = j;
  }
  left[ca] = la;
  left[cb] = lb;
}

// SkipIfHopeless: for the KS metric, whether no boundary whose upper value is among entries
// [i, end) can reach `best_rounded`, with `left` the counts below entry i; if none can, `left`
// becomes the counts below `end` and `prev` the last value of the block.  The bound: at those
// boundaries each p_c = L_c/T_c lies between its values at i and at `end` (L only grows), so
// Spread() <= max_c (L_c + B_c)/T_c - min_c L_c/T_c for the block's counts B, and ks(G) <= `g`,
// the chunk's largest N_c(v)/T_c.  `scratch` is all zeros, one per class, and is left so.
bool SkipIfHopeless(const ValueClassCount* e, std::size_t i, std::size_t end,
                    std::span<const ClassId> present, const double* inv_t, double g,
                    std::int64_t best_rounded, std::vector<std::uint32_t>& left, PrevValue& prev,
                    std::vector<std::uint32_t>& scratch) {
  for (std::size_t k = i; k < end; ++k) scratch[e[k].cls] += e[k].count;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (ClassId c : present) {
    lo = std::min(lo, left[c] * inv_t[c]);
    hi = std::max(hi, (left[c] + scratch[c]) * inv_t[c]);
  }
  const bool skip = CannotReach(hi - lo + g, best_rounded);
  for (ClassId c : present) {
    if (skip) left[c] += scratch[c];
    scratch[c] = 0;
  }
  if (skip) prev = LastValueIn(e, i, end);
  return skip;
}

// ScanChunk scores every candidate boundary whose upper value is in `chunk`, updating `best`;
// `max_at` is the chunk's largest count per class at any one value (its max_at_value summary).
// With `prune` (KS only), a boundary whose bound Spread() + ks(G) cannot reach the best found
// is not scored: Value() costs O(classes), the bound O(1).  Before that, each block of about
// kScanBlock entries is bounded as a whole, and a block that cannot reach the best is passed
// over with its counts added, without keeping KsGrowing's order entry by entry (on the paper's
// nine classes that upkeep was most of the scan).
void ScanChunk(const NumericCounts::Chunk& chunk, const std::uint32_t* max_at,
               std::vector<std::uint32_t>& left, PrevValue prev, const AttributeView& a,
               std::uint64_t rank_base, Scorer& s, bool prune, std::optional<Candidate>& best) {
  if (s.metric() == Metric::kKs && s.present().size() == 2) {
    return ScanTwoClassKs(chunk, max_at, left, prev, a, rank_base, s, prune, best);
  }
  thread_local std::vector<std::uint32_t> at;
  thread_local std::vector<ClassId> at_classes;
  at.assign(left.size(), 0);
  const bool ks = s.metric() == Metric::kKs;
  thread_local KsGrowing ks_left;
  bool synced = false;  // ks_left holds `left`
  const double* inv_t = s.inverse_totals();
  // Locals in the loop, as in ScanTwoClassKs.
  const ValueClassCount* e = chunk.entries.data();
  const std::size_t size = chunk.entries.size();
  // Whether a boundary whose KS merit is at most `bound` can be skipped.
  auto hopeless = [&](double bound) { return prune && best && CannotReach(bound, best->rounded); };
  thread_local std::vector<std::uint32_t> block_counts;
  block_counts.assign(left.size(), 0);
  double g_chunk = 0;  // ks(G) <= this at every boundary of the chunk
  for (ClassId c : s.present()) g_chunk = std::max(g_chunk, max_at[c] * inv_t[c]);
  std::size_t block_end = 0;  // the block being scanned ends here
  std::size_t i = 0;
  while (i < size) {
    if (ks && prune && best && i >= block_end) {
      block_end = BlockEnd(e, size, i);
      if (SkipIfHopeless(e, i, block_end, s.present(), inv_t, g_chunk, best->rounded, left, prev,
                         block_counts)) {
        i = block_end;
        synced = false;
        continue;
      }
    }
    if (ks && !synced) {
      ks_left.Reset(left.data(), s.totals(), s.present());
      synced = true;
    }
    const double v = e[i].value;
    std::size_t j = i;
    at_classes.clear();
    double g_bound = 0;  // max_c N_c(v)/T_c >= ks(G), computed without dividing
    for (; j < size && e[j].value == v; ++j) {
      at[e[j].cls] = e[j].count;
      at_classes.push_back(e[j].cls);
      g_bound = std::max(g_bound, e[j].count * inv_t[e[j].cls]);
    }
    const bool single = j - i == 1;
    if (prev.exists && !(single && prev.single && prev.cls == e[i].cls)) {
      double merit = 0;
      if (!ks) {
        merit = s.NumericMerit(left.data());
      } else if (!hopeless(ks_left.Spread() + g_bound)) {
        const double g = s.KsAtValue(at.data(), at_classes);
        if (!hopeless(ks_left.Spread() + g)) merit = ks_left.Value() + g;
      }
      // A merit of 0 (a boundary the bounds dropped, or one that splits nothing apart) rounds
      // to 0, which Offer() never makes a candidate.
      if (merit > 0) Offer(a, prev.value, v, rank_base + i, merit, best);
    }
    for (std::size_t k = i; k < j; ++k) {
      left[e[k].cls] += e[k].count;
      if (ks) ks_left.Add(e[k].cls, e[k].count);
      at[e[k].cls] = 0;
    }
    prev = {true, v, single, e[i].cls};
    i = j;
  }
}

// A numeric chunk still to scan: its bound and where its counts-below live.
struct PendingChunk {
  double bound;
  const AttributeView* attribute;
  std::size_t chunk;
  std::size_t below;  // offset into the search's prefix-count buffer
};

void SearchSymbolic(const AttributeView& a, Scorer& s, std::optional<Candidate>& best) {
  const std::uint64_t total = [&] {
    std::uint64_t n = 0;
    for (ClassId c : s.present()) n += s.totals()[c];
    return n;
  }();
  for (std::size_t r = 0; r < a.symbol_order->size(); ++r) {
    const std::uint32_t sym = (*a.symbol_order)[r];
    const std::uint32_t* left = a.symbolic->Count(sym);
    if (left == nullptr) continue;
    std::uint64_t n = 0;
    for (ClassId c : s.present()) n += left[c];
    if (n == 0 || n == total) continue;  // does not split the node
    const double merit = s.PartitionMerit(left);
    const std::int64_t rounded = RoundMerit(merit);
    if (rounded <= 0) continue;
    Candidate c;
    c.test.attribute = a.slot;
    c.test.kind = AttributeKind::kSymbolic;
    c.test.symbol = sym;
    c.test.merit = merit;
    c.rounded = rounded;
    c.name = a.name;
    c.rank = r;
    if (!best || Better(c, *best)) best = c;
  }
}

}  // namespace

std::optional<Test> BestTest(std::span<const std::uint32_t> totals,
                             std::span<const AttributeView> attributes,
                             const SearchOptions& options, const Test* hint) {
  if (IsPure(totals)) return std::nullopt;
  Scorer scorer(options.metric, totals);
  std::optional<Candidate> best;
  const bool prune = options.prune && options.metric == Metric::kKs;
  const std::size_t k = totals.size();
  KsChunkBound bounds(totals, scorer.present());
  std::vector<std::uint32_t> left(k);
  // scan scans chunk ci of `a` with `below_ci` the counts below it, sorting it and the chunk
  // before it first (the scan starts from that one's last value).  A boundary's rank (the
  // order of ties within an attribute) is its chunk's index and its place in the chunk:
  // entry counts before it would change as the search sorts tails.
  auto scan = [&](const AttributeView& a, std::size_t ci, const std::uint32_t* below_ci) {
    PrevValue prev;
    if (ci > 0) {
      a.numeric->SortChunk(ci - 1);
      const auto& e = a.numeric->chunks()[ci - 1].entries;
      prev = LastValueIn(e.data(), 0, e.size());
    }
    a.numeric->SortChunk(ci);
    left.assign(below_ci, below_ci + k);
    ScanChunk(a.numeric->chunks()[ci], a.numeric->max_at_value(ci), left, prev, a,
              std::uint64_t{ci} << 32, scorer, prune, best);
  };

  // Symbolic attributes are small and scanned at once.
  for (const AttributeView& a : attributes) {
    if (a.kind == AttributeKind::kSymbolic) SearchSymbolic(a, scorer, best);
  }
  // Then the hint's chunk: the old best is usually close to the new one, so the threshold
  // starts high and most chunks are dropped unsorted.  It is the first chunk of the hint's
  // attribute whose last value is above the cut, or its last one.
  const AttributeView* hinted = nullptr;
  std::size_t hinted_chunk = 0;
  if (prune && hint && hint->kind == AttributeKind::kNumeric) {
    for (const AttributeView& a : attributes) {
      if (a.kind != AttributeKind::kNumeric || a.slot != hint->attribute) continue;
      const std::size_t num_chunks = a.numeric->chunks().size();
      if (num_chunks == 0) break;
      thread_local std::vector<std::uint32_t> below_h;
      below_h.assign(k, 0);
      std::size_t ci = 0;
      for (; ci + 1 < num_chunks && !(a.numeric->last_value(ci) > hint->cut); ++ci) {
        for (std::size_t c = 0; c < k; ++c) below_h[c] += a.numeric->class_totals(ci)[c];
      }
      scan(a, ci, below_h.data());
      hinted = &a;
      hinted_chunk = ci;
      break;
    }
  }

  // The numeric chunks, a run of kRun chunks of one attribute at a time: with pruning, a run is
  // bounded as a whole first (its counts below and its class totals, which also give the next
  // run's counts below), and only the chunks of a run that may reach the best get their counts
  // below, the simple bound, and, if that one keeps them, the tight one (a small sort).  What
  // is left is scanned most promising first (without pruning: every chunk, in order).
  constexpr std::size_t kRun = 8;
  thread_local std::vector<std::uint32_t> below;  // k counts per pending chunk
  thread_local std::vector<PendingChunk> pending;
  below.clear();
  pending.clear();
  thread_local std::vector<std::uint32_t> at;  // the counts below the next chunk
  for (const AttributeView& a : attributes) {
    if (a.kind != AttributeKind::kNumeric) continue;
    const std::size_t num_chunks = a.numeric->chunks().size();
    at.assign(k, 0);
    for (std::size_t first = 0; first < num_chunks; first += kRun) {
      const std::size_t n = std::min(kRun, num_chunks - first);
      if (prune && best &&
          CannotReach(bounds.Run(*a.numeric, first, n, at.data()), best->rounded)) {
        std::copy(bounds.above().begin(), bounds.above().end(), at.begin());
        continue;
      }
      for (std::size_t ci = first; ci < first + n; ++ci) {
        double bound = std::numeric_limits<double>::infinity();
        const bool keep = !prune || [&] {
          if (&a == hinted && ci == hinted_chunk) return false;  // scanned already
          bound = bounds.Simple(*a.numeric, ci, at.data());
          if (best && CannotReach(bound, best->rounded)) return false;
          bound = std::min(bound, bounds.Tight(*a.numeric, ci, at.data()));
          return !(best && CannotReach(bound, best->rounded));
        }();
        if (keep) {
          pending.push_back({bound, &a, ci, below.size()});
          below.insert(below.end(), at.begin(), at.end());
        }
        for (std::size_t c = 0; c < k; ++c) at[c] += a.numeric->class_totals(ci)[c];
      }
    }
  }
  auto scan_pending = [&](const PendingChunk& p) { scan(*p.attribute, p.chunk, &below[p.below]); };
  if (!prune) {
    for (const PendingChunk& p : pending) scan_pending(p);
  } else {
    // Most promising first, so the best merit rises fast and the rest are skipped.
    std::vector<const PendingChunk*> order;
    order.reserve(pending.size());
    for (const PendingChunk& p : pending) order.push_back(&p);
    std::sort(order.begin(), order.end(), [](const PendingChunk* x, const PendingChunk* y) {
      return x->bound > y->bound || (x->bound == y->bound && x < y);
    });
    for (std::size_t i = 0; i < order.size(); ++i) {
      const PendingChunk& p = *order[i];
      if (best && CannotReach(p.bound, best->rounded)) break;  // sorted: none later can do better
      if (i + 1 < order.size()) {  // the next one's entries are fetched while this one is scanned
        const PendingChunk& next = *order[i + 1];
        NumericCounts::PrefetchChunk(next.attribute->numeric->chunks()[next.chunk]);
      }
      scan_pending(p);
    }
  }
  if (!best) return std::nullopt;
  return best->test;
}

}  // namespace oldex::iti::internal
