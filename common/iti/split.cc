#include "common/iti/split.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace oldex::iti::internal {

std::int64_t RoundMerit(double merit) { return std::llround(merit * kMeritScale); }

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
  // Superclass A is every class up to the last gap that reaches the running maximum.
  double max_gap = -1;
  std::size_t last_of_a = 0;
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const double gap = order[k].first - order[k + 1].first;
    if (gap >= max_gap) {
      max_gap = gap;
      last_of_a = k;
    }
  }
  std::uint64_t xa = 0, ta = 0, xb = 0, tb = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const ClassId c = order[k].second;
    if (k <= last_of_a) {
      xa += x[c], ta += t[c];
    } else {
      xb += x[c], tb += t[c];
    }
  }
  return std::fabs(static_cast<double>(xa) / static_cast<double>(ta) -
                   static_cast<double>(xb) / static_cast<double>(tb));
}

KsGrowing::KsGrowing(const std::uint32_t* x, const std::uint32_t* t,
                     std::span<const ClassId> present)
    : t_(t), order_(present.begin(), present.end()) {
  std::size_t k = 0;
  for (ClassId c : present) k = std::max<std::size_t>(k, c + 1);
  x_.assign(k, 0);
  p_.assign(k, 0);
  pos_.assign(k, 0);
  for (ClassId c : present) {
    x_[c] = x[c];
    p_[c] = static_cast<double>(x[c]) / static_cast<double>(t[c]);
  }
  std::stable_sort(order_.begin(), order_.end(),
                   [&](ClassId a, ClassId b) { return p_[a] > p_[b]; });
  for (std::uint32_t i = 0; i < order_.size(); ++i) pos_[order_[i]] = i;
}

void KsGrowing::Add(ClassId c, std::uint32_t n) {
  x_[c] += n;
  p_[c] = static_cast<double>(x_[c]) / static_cast<double>(t_[c]);
  // p rose: move c forward past every class it now precedes in (p desc, class asc) order.
  std::uint32_t i = pos_[c];
  while (i > 0) {
    const ClassId prev = order_[i - 1];
    if (p_[prev] > p_[c] || (p_[prev] == p_[c] && prev < c)) break;
    order_[i] = prev;
    pos_[prev] = i;
    --i;
  }
  order_[i] = c;
  pos_[c] = i;
}

double KsGrowing::Value() const {
  const std::size_t m = order_.size();
  if (m < 2) return 0;
  double max_gap = -1;
  std::size_t last_of_a = 0;
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const double gap = p_[order_[k]] - p_[order_[k + 1]];
    if (gap >= max_gap) {
      max_gap = gap;
      last_of_a = k;
    }
  }
  std::uint64_t xa = 0, ta = 0, xb = 0, tb = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const ClassId c = order_[k];
    if (k <= last_of_a) {
      xa += x_[c], ta += t_[c];
    } else {
      xb += x_[c], tb += t_[c];
    }
  }
  return std::fabs(static_cast<double>(xa) / static_cast<double>(ta) -
                   static_cast<double>(xb) / static_cast<double>(tb));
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
  std::size_t rank = 0;  // position within the attribute: cut order, or symbol name order
};

bool Better(const Candidate& a, const Candidate& b) {
  if (a.rounded != b.rounded) return a.rounded > b.rounded;
  if (*a.name != *b.name) return *a.name < *b.name;
  return a.rank < b.rank;
}

// Scorer evaluates merits at one node.  For a numeric boundary at v(j) the KS metric looks at
// L (counts below v(j)) and G = T - N(v(j)) (reference/iti.md: this, not T - L, is what the C
// program computes); the entropy metrics compare L with R = T - L.
class Scorer {
 public:
  Scorer(Metric metric, std::span<const std::uint32_t> totals) : metric_(metric), t_(totals) {
    for (std::size_t c = 0; c < t_.size(); ++c) {
      if (t_[c] > 0) present_.push_back(static_cast<ClassId>(c));
      total_ += t_[c];
    }
    right_.resize(t_.size());
    h_total_ = Entropy(t_.data(), t_.size());
  }

  Metric metric() const { return metric_; }
  std::span<const ClassId> present() const { return present_; }
  const std::uint32_t* totals() const { return t_.data(); }

  // Numeric, entropy metrics: L below the boundary.
  double NumericMerit(const std::uint32_t* left) { return EntropyMerit(left); }

  // Numeric, KS: ks(G) for G = T - N(v(j)), `at` = N(v(j)), `single` = its only class if one.
  // With one class c at v(j), every other class has p = 1 and c is alone in superclass B, so
  // KsDistance() computes |1 - (T_c - N_c)/T_c|; this returns that same expression.
  double KsAtValue(const std::uint32_t* at, std::optional<ClassId> single) {
    if (single) {
      const ClassId c = *single;
      return std::fabs(1.0 - static_cast<double>(t_[c] - at[c]) / static_cast<double>(t_[c]));
    }
    for (ClassId c : present_) right_[c] = t_[c] - at[c];
    return KsDistance(right_.data(), t_.data(), present_);
  }

  // A binary partition given by its left counts (symbolic tests).
  double PartitionMerit(const std::uint32_t* left) {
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
  std::uint64_t total_ = 0;
  double h_total_ = 0;
};

// Bound on the KS merit of any boundary whose upper value v(j) lies in chunk `c`, given the
// counts L0 below the chunk.  ks(X) never exceeds max p - min p (a difference of two weighted
// means of the p's), L only grows across the chunk, and ks(G) <= max_c N_c(v)/T_c.
double KsChunkBound(const NumericCounts::Chunk& c, const std::vector<std::uint32_t>& below,
                    const Scorer& s) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0, g = 0;
  const std::uint32_t* t = s.totals();
  for (ClassId k : s.present()) {
    const double tk = static_cast<double>(t[k]);
    lo = std::min(lo, below[k] / tk);
    hi = std::max(hi, (below[k] + c.class_totals[k]) / tk);
    g = std::max(g, c.max_at_value[k] / tk);
  }
  return (hi - lo) + g;
}

// The value groups of a numeric attribute are scanned chunk by chunk.  A boundary belongs to
// the chunk holding its upper value; to score a chunk's first boundary the scan needs the
// previous chunk's last value and whether it held one class or several.
struct PrevValue {
  bool exists = false;
  double value = 0;
  bool single = false;
  ClassId cls = 0;
};

PrevValue LastValueOf(const NumericCounts::Chunk& c) {
  PrevValue p;
  p.exists = true;
  p.value = c.entries.back().value;
  std::size_t n = 0;
  for (auto it = c.entries.rbegin(); it != c.entries.rend() && it->value == p.value; ++it) {
    ++n;
    p.cls = it->cls;
  }
  p.single = n == 1;
  return p;
}

// ScanChunk scores every candidate boundary whose upper value is in `chunk`, updating `best`.
void ScanChunk(const NumericCounts::Chunk& chunk, std::vector<std::uint32_t> left, PrevValue prev,
               const AttributeView& a, std::size_t rank_base, Scorer& s,
               std::optional<Candidate>& best) {
  thread_local std::vector<std::uint32_t> at;
  at.assign(left.size(), 0);
  const bool ks = s.metric() == Metric::kKs;
  std::optional<KsGrowing> ks_left;
  if (ks) ks_left.emplace(left.data(), s.totals(), s.present());
  const auto& e = chunk.entries;
  std::size_t i = 0;
  while (i < e.size()) {
    const double v = e[i].value;
    std::size_t j = i;
    while (j < e.size() && e[j].value == v) {
      at[e[j].cls] = e[j].count;
      ++j;
    }
    const bool single = j - i == 1;
    if (prev.exists && !(single && prev.single && prev.cls == e[i].cls)) {
      const double merit =
          ks ? ks_left->Value() + s.KsAtValue(at.data(), single ? std::optional(e[i].cls)
                                                                 : std::nullopt)
             : s.NumericMerit(left.data());
      const std::int64_t rounded = RoundMerit(merit);
      if (rounded > 0) {
        Candidate c;
        c.test.attribute = a.slot;
        c.test.kind = AttributeKind::kNumeric;
        c.test.cut = prev.value + (v - prev.value) / 2;
        c.test.merit = merit;
        c.rounded = rounded;
        c.name = a.name;
        c.rank = rank_base + i;
        if (!best || Better(c, *best)) best = c;
      }
    }
    for (std::size_t k = i; k < j; ++k) {
      left[e[k].cls] += e[k].count;
      if (ks) ks_left->Add(e[k].cls, e[k].count);
      at[e[k].cls] = 0;
    }
    prev = {true, v, single, e[i].cls};
    i = j;
  }
}

struct PendingChunk {
  double bound;
  const AttributeView* attribute;
  std::size_t chunk;
  std::size_t rank_base;
  std::vector<std::uint32_t> below;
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
                             const SearchOptions& options) {
  if (IsPure(totals)) return std::nullopt;
  Scorer scorer(options.metric, totals);
  std::optional<Candidate> best;
  const bool prune = options.prune && options.metric == Metric::kKs;

  // Every numeric chunk becomes a pending scan with its bound; symbolic attributes are small
  // and scanned at once.
  std::vector<PendingChunk> pending;
  for (const AttributeView& a : attributes) {
    if (a.kind == AttributeKind::kSymbolic) {
      SearchSymbolic(a, scorer, best);
      continue;
    }
    std::vector<std::uint32_t> below(totals.size(), 0);
    std::size_t rank_base = 0;
    const auto& chunks = a.numeric->chunks();
    for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
      const double bound =
          prune ? KsChunkBound(chunks[ci], below, scorer) : std::numeric_limits<double>::infinity();
      pending.push_back({bound, &a, ci, rank_base, below});
      for (std::size_t k = 0; k < below.size(); ++k) below[k] += chunks[ci].class_totals[k];
      rank_base += chunks[ci].entries.size();
    }
  }
  // Most promising first, so the best merit rises fast and the rest are skipped.  A chunk is
  // skipped only when its bound rounds strictly below the best rounded merit found, so ties
  // (which the name and cut order settle) are always scanned.
  if (prune) {
    std::stable_sort(pending.begin(), pending.end(),
                     [](const PendingChunk& x, const PendingChunk& y) { return x.bound > y.bound; });
  }
  for (PendingChunk& p : pending) {
    if (prune && best && p.bound * kMeritScale + 1e-6 < static_cast<double>(best->rounded) - 0.5) {
      break;  // sorted by bound: no later chunk can do better
    }
    const auto& chunks = p.attribute->numeric->chunks();
    PrevValue prev;
    if (p.chunk > 0) prev = LastValueOf(chunks[p.chunk - 1]);
    ScanChunk(chunks[p.chunk], std::move(p.below), prev, *p.attribute, p.rank_base, scorer, best);
  }
  if (!best) return std::nullopt;
  return best->test;
}

}  // namespace oldex::iti::internal
