// Fuzz target: request validation and sequence decoding.  Any bytes parsed as
// oldex.v1.TrainRequest are validated sequence by sequence as the server does (ToSequence
// against a fixed-joint session and an "any joints" one); a sequence that passes converts to an
// OLDEX example.
#include <cstdint>

#include "server/convert.h"
#include "tests/fuzz/fuzz_init.h"

namespace {

oldex::v1::SessionConfig Config(bool any_joints) {
  oldex::v1::SessionConfig c;
  if (!any_joints) {
    c.add_joint_names("theta2");
    c.add_joint_names("theta3");
  }
  return *oldex::server::NormalizeConfig(c, {});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const oldex::v1::SessionConfig fixed = Config(false), any = Config(true);
  oldex::v1::TrainRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  for (const oldex::v1::JointSequence& s : request.sequences()) {
    for (const auto* config : {&fixed, &any}) {
      auto seq = oldex::server::ToSequence(s, *config, {}, "sequences[0]", true);
      if (seq.ok()) (void)oldex::behavior::ToExample(*seq);
    }
  }
  return 0;
}
