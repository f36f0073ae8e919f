#include "common/streams/streams.h"

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "absl/strings/str_format.h"

namespace oldex::streams {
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

}  // namespace

Stream Stagger(const StaggerOptions& o) {
  std::mt19937_64 rng(o.seed);
  static const char* kSizes[] = {"small", "medium", "large"};
  static const char* kColors[] = {"red", "green", "blue"};
  static const char* kShapes[] = {"square", "circle", "triangle"};
  std::vector<std::string> concepts;
  for (char c : o.concepts) concepts.emplace_back(1, c);
  return Blocks(concepts, o.per_concept, o.chunk, [&](int block) {
    const std::string size = kSizes[rng() % 3], color = kColors[rng() % 3],
                      shape = kShapes[rng() % 3];
    const char c = o.concepts[static_cast<std::size_t>(block)];
    const bool yes = c == 'A'   ? size == "small" && color == "red"
                     : c == 'B' ? color == "green" || shape == "circle"
                                : size != "small";
    return context::Example{yes ? "yes" : "no",
                            {{"size", size}, {"color", color}, {"shape", shape}}};
  });
}

Stream Sea(const SeaOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> value(0, 10), unit(0, 1);
  std::vector<std::string> concepts;
  for (double t : o.thresholds) concepts.push_back(absl::StrFormat("theta=%g", t));
  return Blocks(concepts, o.per_concept, o.chunk, [&](int block) {
    const double f1 = value(rng), f2 = value(rng), f3 = value(rng);
    bool yes = f1 + f2 <= o.thresholds[static_cast<std::size_t>(block)];
    if (unit(rng) < o.noise) yes = !yes;
    return context::Example{yes ? "yes" : "no", {{"f1", f1}, {"f2", f2}, {"f3", f3}}};
  });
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
    if (e.kind == context::EventKind::kDrift) out.push_back(e.iteration - 1);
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

}  // namespace oldex::streams
