// make_seeds — writes the fuzz targets' seed corpus (tests/fuzz/corpus/TARGET/…): valid inputs
// of every kind a target reads, so fuzzing starts from the real formats.  The committed corpus
// was made with `oldex_fuzz_seeds tests/fuzz/corpus`; run it again after a format changes.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/context/state.h"
#include "common/experiments/simulator.h"
#include "common/iti/inducer.h"
#include "common/iti/tree_proto.h"
#include "oldex/v1/admin.pb.h"
#include "robotd/serial/rcb1_protocol.h"
#include "tests/testing/paper_requests.h"

namespace fs = std::filesystem;
using namespace oldex;

namespace {

void Put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary | std::ios::trunc) << bytes;
}

// The paper's data through OLDEX, `repetitions` iterations.
context::Delimiter Delimited(int repetitions) {
  context::Delimiter d;
  experiments::DelimitRepetitions(experiments::Simulate({.seed = 3,
                                                         .repetitions = repetitions,
                                                         .instances_per_behavior = 2,
                                                         .break_at = repetitions / 2,
                                                         .broken = experiments::Broken::kOne}),
                                  d);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: oldex_fuzz_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (int reps : {1, 4, 12}) {
    context::Delimiter d = Delimited(reps);
    Put(out / "oldex_state", "imitation-" + std::to_string(reps),
        context::SaveState(d).SerializeAsString());
    Put(out / "tree_proto", "imitation-" + std::to_string(reps),
        iti::ToProto(d.CurrentTree()).SerializeAsString());
  }
  const auto requests =
      testing::PaperIterations("fuzz", {.seed = 5, .repetitions = 3, .instances_per_behavior = 1});
  for (std::size_t i = 0; i < requests.size(); ++i) {
    Put(out / "train_request", "iteration-" + std::to_string(i), requests[i].SerializeAsString());
  }
  // Missing angles: a few frames of each sequence lack one joint.
  v1::TrainRequest missing = requests[1];
  for (int k = 0; k < missing.sequences_size(); ++k) {
    v1::JointSequence* s = missing.mutable_sequences(k);
    for (int f = 0; f < s->frames_size(); ++f) {
      if ((k + f) % 5 == 0) {
        s->mutable_frames(f)->add_missing_joints(
            static_cast<std::uint32_t>(k % s->joint_names_size()));
      }
    }
  }
  Put(out / "train_request", "missing-angles", missing.SerializeAsString());
  v1::SessionExport e;
  e.set_format_version(1);
  e.set_name("fuzz");
  e.mutable_config()->add_joint_names("theta2");
  e.mutable_config()->add_joint_names("theta3");
  for (const auto& r : requests) {
    *e.add_log()->mutable_sequences()->mutable_sequences() = r.sequences();
    e.add_log()->set_end_iteration(r.end_iteration());
  }
  Put(out / "session_import", "three-iterations", e.SerializeAsString());
  Put(out / "dataset", "small.csv", "theta2_01,theta3_01,label\n10,90,waving\n?,95,cheer\n");
  Put(out / "dataset", "small.arff",
      "@relation r\n@attribute a numeric\n@attribute c {x,y}\n@data\n1,x\n2,y\n?,x\n");
  // C4.5: the names file, a NUL, the data (tests/fuzz/dataset_fuzzer.cc splits them there).
  Put(out / "dataset", "c45-symbolic",
      std::string("yes,no.\n\noutlook: sunny, overcast, rain.\ntemperature: continuous.\n") + '\0' +
          "sunny,85,no.\novercast,83,yes.\nrain,?,yes.\nsunny,70,yes.\n");
  // RCB-1 replies: the board byte first, then the reply (a positions reply and an ACK).
  std::vector<std::uint8_t> reply = {0};  // board 0, then 12 channels at 90 degrees
  reply.insert(reply.end(), robotd::rcb1::kChannels, 90);
  reply.push_back(robotd::rcb1::Checksum(reply));
  const std::string positions = std::string(1, '\0') + std::string(reply.begin(), reply.end());
  Put(out / "rcb1_reply", "positions-board0", positions);
  Put(out / "rcb1_reply", "ack-board0", std::string("\0\0\x06", 3));  // board 0: [00 06]
  std::printf("seeds written under %s\n", out.c_str());
  return 0;
}
