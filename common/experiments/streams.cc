#include "common/experiments/streams.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "absl/strings/str_format.h"
#include "common/context/sequence_example.h"

namespace oldex::experiments {
namespace {

// Blocks lays out `per_concept` examples per block in chunks of `chunk` examples.
template <typename Make>
Stream Blocks(const std::vector<std::string>& concepts, int per_concept, int chunk, Make make) {
  Stream s;
  s.block_concepts = concepts;
  const int size = std::max(chunk, 1);
  int n = 0;
  for (int b = 0; b < static_cast<int>(concepts.size()); ++b) {
    s.block_first_chunk.push_back(n / size);
    if (b > 0) s.changes.push_back(n / size);
    for (int i = 0; i < per_concept; ++i, ++n) s.examples.push_back({n / size, b, make(b)});
  }
  s.chunks = n == 0 ? 0 : (n - 1) / size + 1;
  return s;
}

// Draws from the raw generator, so the newer streams are the same with any standard library.
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

int UniformInt(std::mt19937_64& rng, int n) {
  return static_cast<int>(rng() % static_cast<unsigned>(n));
}

double Gaussian(std::mt19937_64& rng) {  // Box–Muller
  const double u = 1.0 - Uniform(rng), v = Uniform(rng);
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
}

// ConceptRng gives a concept letter's own generator: the same seed and letter, the same draws.
std::mt19937_64 ConceptRng(std::uint64_t seed, char letter) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(static_cast<unsigned char>(letter))};
  return std::mt19937_64(seq);
}

std::vector<std::string> Letters(const std::string& concepts) {
  std::vector<std::string> out;
  for (char c : concepts) out.emplace_back(1, c);
  return out;
}

std::vector<std::string> Numbered(const char* prefix, int n, int first = 1) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back(absl::StrFormat("%s%d", prefix, first + i));
  return out;
}

struct Applicant {
  double salary, commission;
  int age, elevel, car, zipcode;
  double hvalue;
  int hyears;
  double loan;
};

bool In(double v, double lo, double hi) { return lo <= v && v <= hi; }

// AgrawalGroupA is function `f` (1–10) of Agrawal, Imielinski & Swami (1993), as MOA states it.
bool AgrawalGroupA(int f, const Applicant& a) {
  const bool young = a.age < 40, middle = a.age >= 40 && a.age < 60;
  const double s = a.salary, total = a.salary + a.commission;
  switch (f) {
    case 1:
      return a.age < 40 || a.age >= 60;
    case 2:
      return young ? In(s, 50e3, 100e3) : middle ? In(s, 75e3, 125e3) : In(s, 25e3, 75e3);
    case 3:
      return young ? a.elevel <= 1 : middle ? In(a.elevel, 1, 3) : a.elevel >= 2;
    case 4:
      if (young) return a.elevel <= 1 ? In(s, 25e3, 75e3) : In(s, 50e3, 100e3);
      if (middle) return In(a.elevel, 1, 3) ? In(s, 50e3, 100e3) : In(s, 75e3, 125e3);
      return a.elevel >= 2 ? In(s, 50e3, 100e3) : In(s, 25e3, 75e3);
    case 5:
      if (young) return In(s, 50e3, 100e3) ? In(a.loan, 100e3, 300e3) : In(a.loan, 200e3, 400e3);
      if (middle) return In(s, 75e3, 125e3) ? In(a.loan, 200e3, 400e3) : In(a.loan, 300e3, 500e3);
      return In(s, 25e3, 75e3) ? In(a.loan, 300e3, 500e3) : In(a.loan, 100e3, 300e3);
    case 6:
      return young    ? In(total, 50e3, 100e3)
             : middle ? In(total, 75e3, 125e3)
                      : In(total, 25e3, 75e3);
    case 7:
      return 0.67 * total - 0.2 * a.loan - 20e3 > 0;
    case 8:
      return 0.67 * total - 5e3 * a.elevel - 20e3 > 0;
    case 9:
      return 0.67 * total - 5e3 * a.elevel - 0.2 * a.loan - 10e3 > 0;
    default: {
      const double equity = a.hyears >= 20 ? 0.1 * a.hvalue * (a.hyears - 20) : 0;
      return 0.67 * total - 5e3 * a.elevel + 0.2 * equity - 10e3 > 0;
    }
  }
}

}  // namespace

Stream Stagger(const StaggerOptions& o) {
  std::mt19937_64 rng(o.seed);
  static const char* kSizes[] = {"small", "medium", "large"};
  static const char* kColors[] = {"red", "green", "blue"};
  static const char* kShapes[] = {"square", "circle", "triangle"};
  Stream s = Blocks(Letters(o.concepts), o.per_concept, o.chunk, [&](int block) {
    const std::string size = kSizes[rng() % 3], color = kColors[rng() % 3],
                      shape = kShapes[rng() % 3];
    const char c = o.concepts[static_cast<std::size_t>(block)];
    const bool yes = c == 'A'   ? size == "small" && color == "red"
                     : c == 'B' ? color == "green" || shape == "circle"
                                : size != "small";
    return context::Example{yes ? "yes" : "no",
                            {{"size", size}, {"color", color}, {"shape", shape}}};
  });
  s.attributes = {"size", "color", "shape"};
  return s;
}

Stream Sea(const SeaOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> value(0, 10), unit(0, 1);
  std::vector<std::string> concepts;
  for (double t : o.thresholds) concepts.push_back(absl::StrFormat("theta=%g", t));
  Stream s = Blocks(concepts, o.per_concept, o.chunk, [&](int block) {
    const double f1 = value(rng), f2 = value(rng), f3 = value(rng);
    bool yes = f1 + f2 <= o.thresholds[static_cast<std::size_t>(block)];
    if (unit(rng) < o.noise) yes = !yes;
    return context::Example{yes ? "yes" : "no", {{"f1", f1}, {"f2", f2}, {"f3", f3}}};
  });
  s.attributes = {"f1", "f2", "f3"};
  return s;
}

Stream Agrawal(const AgrawalOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::vector<std::string> concepts;
  for (int f : o.functions) concepts.push_back(absl::StrFormat("F%d", f));
  Stream s = Blocks(concepts, o.per_concept, o.chunk, [&](int block) {
    Applicant a;
    a.salary = 20e3 + 130e3 * Uniform(rng);
    a.commission = a.salary >= 75e3 ? 0 : 10e3 + 65e3 * Uniform(rng);
    a.age = 20 + UniformInt(rng, 61);
    a.elevel = UniformInt(rng, 5);
    a.car = 1 + UniformInt(rng, 20);
    a.zipcode = UniformInt(rng, 9);
    a.hvalue = (9 - a.zipcode) * 100e3 * (0.5 + Uniform(rng));
    a.hyears = 1 + UniformInt(rng, 30);
    a.loan = 500e3 * Uniform(rng);
    bool yes = AgrawalGroupA(o.functions[static_cast<std::size_t>(block)], a);
    if (Uniform(rng) < o.noise) yes = !yes;
    return context::Example{yes ? "yes" : "no",
                            {{"salary", a.salary},
                             {"commission", a.commission},
                             {"age", static_cast<double>(a.age)},
                             {"elevel", absl::StrFormat("e%d", a.elevel)},
                             {"car", absl::StrFormat("car%d", a.car)},
                             {"zipcode", absl::StrFormat("zip%d", a.zipcode)},
                             {"hvalue", a.hvalue},
                             {"hyears", static_cast<double>(a.hyears)},
                             {"loan", a.loan}}};
  });
  s.attributes = {"salary",  "commission", "age",    "elevel", "car",
                  "zipcode", "hvalue",     "hyears", "loan"};
  return s;
}

Stream Hyperplane(const HyperplaneOptions& o) {
  std::mt19937_64 rng(o.seed);
  const auto d = static_cast<std::size_t>(std::max(o.dimensions, 1));
  std::map<char, std::vector<double>> weights;
  for (char c : o.concepts) {
    if (weights.count(c)) continue;
    std::mt19937_64 own = ConceptRng(o.seed, c);
    for (std::size_t i = 0; i < d; ++i) weights[c].push_back(Uniform(own));
  }
  const std::vector<std::string> names = Numbered("x", static_cast<int>(d));
  int current_block = -1, in_block = 0;
  std::vector<double> w(d);
  Stream s = Blocks(Letters(o.concepts), o.per_concept, o.chunk, [&](int block) {
    if (block != current_block) {
      current_block = block;
      in_block = 0;
    }
    const std::vector<double>& to = weights[o.concepts[static_cast<std::size_t>(block)]];
    const double t = block == 0 || in_block >= o.transition
                         ? 1.0
                         : static_cast<double>(in_block + 1) / std::max(o.transition, 1);
    const std::vector<double>& from =
        block == 0 ? to : weights[o.concepts[static_cast<std::size_t>(block) - 1]];
    ++in_block;
    context::Example x;
    double sum = 0, total = 0;
    for (std::size_t i = 0; i < d; ++i) {
      w[i] = (1 - t) * from[i] + t * to[i];
      const double v = Uniform(rng);
      sum += w[i] * v;
      total += w[i];
      x.values[names[i]] = v;
    }
    bool yes = sum >= 0.5 * total;
    if (Uniform(rng) < o.noise) yes = !yes;
    x.label = yes ? "yes" : "no";
    return x;
  });
  s.attributes = names;
  return s;
}

namespace {

struct Centroid {
  std::vector<double> centre, direction;
  int cls = 0;
  double spread = 0, weight = 0;
};

std::vector<Centroid> DrawCentroids(const RbfOptions& o, char letter, std::size_t d) {
  std::mt19937_64 own = ConceptRng(o.seed, letter);
  std::vector<Centroid> out(static_cast<std::size_t>(std::max(o.centroids, 1)));
  for (Centroid& c : out) {
    double norm = 0;
    for (std::size_t i = 0; i < d; ++i) {
      c.centre.push_back(Uniform(own));
      c.direction.push_back(Gaussian(own));
      norm += c.direction.back() * c.direction.back();
    }
    for (double& v : c.direction) v /= std::sqrt(norm);
    c.cls = UniformInt(own, std::max(o.classes, 1));
    c.spread = Uniform(own);
    c.weight = Uniform(own);
  }
  return out;
}

}  // namespace

Stream Rbf(const RbfOptions& o) {
  std::mt19937_64 rng(o.seed);
  const auto d = static_cast<std::size_t>(std::max(o.dimensions, 1));
  const std::vector<std::string> names = Numbered("x", static_cast<int>(d));
  const std::vector<std::string> labels = Numbered("c", std::max(o.classes, 1), 0);
  std::vector<Centroid> centroids;
  double total_weight = 0;
  int current_block = -1;
  Stream s = Blocks(Letters(o.concepts), o.per_concept, o.chunk, [&](int block) {
    if (block != current_block) {
      current_block = block;
      centroids = DrawCentroids(o, o.concepts[static_cast<std::size_t>(block)], d);
      total_weight = 0;
      for (const Centroid& c : centroids) total_weight += c.weight;
    }
    double pick = Uniform(rng) * total_weight;
    std::size_t k = 0;
    while (k + 1 < centroids.size() && pick >= centroids[k].weight) pick -= centroids[k++].weight;
    const Centroid& c = centroids[k];
    std::vector<double> offset(d);
    double norm = 0;
    for (double& v : offset) {
      v = Gaussian(rng);
      norm += v * v;
    }
    const double length = Gaussian(rng) * c.spread / std::sqrt(norm);
    context::Example x;
    x.label = labels[static_cast<std::size_t>(c.cls)];
    for (std::size_t i = 0; i < d; ++i) x.values[names[i]] = c.centre[i] + offset[i] * length;
    for (Centroid& m : centroids) {  // every centroid moves, bouncing off the cube's faces
      for (std::size_t i = 0; i < d; ++i) {
        double& p = m.centre[i];
        p += m.direction[i] * o.speed;
        if (p < 0 || p > 1) {
          m.direction[i] = -m.direction[i];
          p = std::clamp(p, 0.0, 1.0);
        }
      }
    }
    return x;
  });
  s.attributes = names;
  return s;
}

Stream ImitationGame(const experiments::SimulatorOptions& options) {
  Stream s;
  std::set<std::string> all_joints, attributes;
  const std::vector<experiments::SimulatedSequence> data = experiments::Simulate(options);
  for (const experiments::SimulatedSequence& d : data) {
    all_joints.insert(d.sequence.joints.begin(), d.sequence.joints.end());
  }
  // The joints present in each repetition (a joint whose angles are all missing is lost).
  std::map<int, std::set<std::string>> present;
  for (const experiments::SimulatedSequence& d : data) {
    context::Example e = context::ToExample(d.sequence);
    for (const auto& [name, value] : e.values) {
      attributes.insert(name);
      present[d.sequence.iteration].insert(context::PlaceOf(name).source);
    }
    s.examples.push_back({d.sequence.iteration, 0, std::move(e)});
  }
  std::map<int, int> block_of;
  for (const auto& [repetition, joints] : present) {
    std::string concept_name;
    for (const std::string& j : all_joints) {
      if (!joints.count(j)) concept_name += (concept_name.empty() ? "without " : ", ") + j;
    }
    if (concept_name.empty()) concept_name = "all joints";
    if (s.block_concepts.empty() || s.block_concepts.back() != concept_name) {
      if (!s.block_concepts.empty()) s.changes.push_back(repetition);
      s.block_concepts.push_back(concept_name);
      s.block_first_chunk.push_back(repetition);
    }
    block_of[repetition] = static_cast<int>(s.block_concepts.size()) - 1;
  }
  // A repetition whose angles are all missing has no joints: it stays in the block before it.
  int block = 0;
  for (StreamExample& x : s.examples) {
    if (auto it = block_of.find(x.chunk); it != block_of.end()) block = it->second;
    x.block = block;
    s.chunks = std::max(s.chunks, x.chunk + 1);
  }
  s.attributes.assign(attributes.begin(), attributes.end());
  return s;
}

std::vector<context::ContextEvent> Delimit(const Stream& stream, context::Delimiter& oldex) {
  std::vector<context::ContextEvent> events;
  std::size_t i = 0;
  for (int chunk = 0; chunk < stream.chunks; ++chunk) {
    for (; i < stream.examples.size() && stream.examples[i].chunk == chunk; ++i) {
      (void)oldex.Observe(stream.examples[i].example);  // generated examples are valid
    }
    for (context::ContextEvent& e : oldex.EndIteration()) events.push_back(std::move(e));
  }
  return events;
}

std::vector<int> DriftAlarms(const std::vector<context::ContextEvent>& events) {
  std::vector<int> out;
  for (const context::ContextEvent& e : events) {
    // A drift, or a drift declared by evidence that re-used a stored context.
    if (e.kind == context::EventKind::kDrift ||
        (e.kind == context::EventKind::kRecurrence && e.evidence)) {
      out.push_back(e.iteration - 1);
    }
  }
  return out;
}

ChangeScore ScoreAlarms(const std::vector<int>& alarms, const std::vector<int>& changes) {
  ChangeScore s;
  s.changes = static_cast<int>(changes.size());
  std::vector<bool> used(alarms.size(), false);
  for (std::size_t c = 0; c < changes.size(); ++c) {
    const int from = changes[c];
    const bool last = c + 1 == changes.size();
    for (std::size_t a = 0; a < alarms.size(); ++a) {
      if (alarms[a] < from || (!last && alarms[a] >= changes[c + 1])) continue;
      used[a] = true;
      s.delays.push_back(alarms[a] - from);
      break;
    }
  }
  s.detected = static_cast<int>(s.delays.size());
  s.missed = s.changes - s.detected;
  s.false_alarms = static_cast<int>(std::count(used.begin(), used.end(), false));
  return s;
}

std::vector<int> ContextPerChunk(const std::vector<context::ContextEvent>& events, int chunks) {
  std::vector<int> out(static_cast<std::size_t>(std::max(chunks, 0)), -1);
  int current = -1;
  std::size_t e = 0;
  for (int chunk = 0; chunk < chunks; ++chunk) {
    for (; e < events.size() && events[e].iteration - 1 <= chunk; ++e) {
      current = events[e].to_context;
    }
    out[static_cast<std::size_t>(chunk)] = current;
  }
  return out;
}

ReuseScore ScoreReuse(const Stream& stream, const std::vector<int>& context_at) {
  ReuseScore r;
  std::map<std::string, std::set<int>> served;  // concept -> contexts current in its blocks
  const int blocks = static_cast<int>(stream.block_concepts.size());
  for (int b = 0; b < blocks; ++b) {
    const int first = stream.block_first_chunk[static_cast<std::size_t>(b)];
    const int end =
        b + 1 < blocks ? stream.block_first_chunk[static_cast<std::size_t>(b) + 1] : stream.chunks;
    const std::string& concept_name = stream.block_concepts[static_cast<std::size_t>(b)];
    auto it = served.find(concept_name);
    if (it != served.end()) {
      ++r.recurring_blocks;
      const int last = std::max(first, end - 1);
      if (last < static_cast<int>(context_at.size()) &&
          it->second.count(context_at[static_cast<std::size_t>(last)])) {
        ++r.reused;
      }
    }
    for (int c = first; c < end && c < static_cast<int>(context_at.size()); ++c) {
      served[concept_name].insert(context_at[static_cast<std::size_t>(c)]);
    }
  }
  return r;
}

double ConceptF1(const Stream& stream, const std::vector<int>& context_at) {
  // Examples per (concept, context), per concept and per context.
  std::map<std::string, std::map<int, double>> both;
  std::map<std::string, double> per_concept;
  std::map<int, double> per_context;
  for (const StreamExample& x : stream.examples) {
    if (x.chunk < 0 || x.chunk >= static_cast<int>(context_at.size())) continue;
    const std::string& c = stream.block_concepts[static_cast<std::size_t>(x.block)];
    const int k = context_at[static_cast<std::size_t>(x.chunk)];
    both[c][k] += 1;
    per_concept[c] += 1;
    per_context[k] += 1;
  }
  if (per_concept.empty()) return 0;
  double sum = 0;
  for (const auto& [c, by_context] : both) {
    double best = 0;
    for (const auto& [k, n] : by_context) {
      best = std::max(best, 2 * n / (per_concept[c] + per_context[k]));
    }
    sum += best;
  }
  return sum / static_cast<double>(per_concept.size());
}

}  // namespace oldex::experiments
