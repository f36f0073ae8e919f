// paper_requests.h — the paper's simulated data as oldex.v1 Train requests, one per
// repetition, each ending its iteration (iteration = repetition + 1).
#pragma once

#include <string>
#include <vector>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "oldex/v1/learner.pb.h"

namespace oldex::testing {

inline std::vector<v1::TrainRequest> PaperIterations(const std::string& session,
                                                     const experiments::SimulatorOptions& o) {
  std::vector<v1::TrainRequest> out;
  for (const experiments::SimulatedSequence& s : experiments::Simulate(o)) {
    const int r = s.sequence.iteration;
    if (out.size() <= static_cast<std::size_t>(r)) {
      out.emplace_back();
      out.back().set_session(session);
      out.back().set_end_iteration(r + 1);
      out.back().set_request_id(static_cast<std::uint64_t>(r));
    }
    *out.back().add_sequences() = api::ToProto(s.sequence);
  }
  return out;
}

}  // namespace oldex::testing
