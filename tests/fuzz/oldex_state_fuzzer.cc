// Fuzz target: a checkpoint's OLDEX state (the server restores these from its store).  Any
// bytes parsed as oldex.v1.OldexState must be refused by RestoreState with a status or give a
// delimiter that keeps working: it observes an example, ends an iteration and saves again.
// Properties: what a restored delimiter saves restores again, to a delimiter that saves the
// same state (save -> restore -> save is a fixed point), before and after it goes on.
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <cstdint>
#include <string>

#include "common/context/state.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_init.h"

namespace {

// Bytes: the deterministic serialization (map entries in key order), so that equal states give
// equal bytes; NaN values compare as bits, which a field-by-field comparison would not.
std::string Bytes(const oldex::v1::OldexState& m) {
  std::string out;
  {
    google::protobuf::io::StringOutputStream stream(&out);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    m.SerializeToCodedStream(&coded);
  }
  return out;
}

// SavesTheSameAfterARestore checks the fixed point for `d`.
void SavesTheSameAfterARestore(const oldex::context::Delimiter& d) {
  const oldex::v1::OldexState saved = oldex::context::SaveState(d);
  auto again = oldex::context::RestoreState({}, saved);
  FuzzRequire(again.ok(), "a state the delimiter saved restores");
  FuzzRequire(Bytes(saved) == Bytes(oldex::context::SaveState(*again)),
              "save -> restore -> save gives the state saved");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  oldex::v1::OldexState message;
  if (!message.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto restored = oldex::context::RestoreState({}, message);
  if (!restored.ok()) return 0;
  FuzzAccepted();
  SavesTheSameAfterARestore(*restored);
  oldex::context::Example e{"waving", {{"theta2_01", 10.0}, {"theta2_02", 20.0}}};
  (void)restored->Observe(e);
  (void)restored->EndIteration();
  (void)restored->Classify(e);
  SavesTheSameAfterARestore(*restored);
  return 0;
}
