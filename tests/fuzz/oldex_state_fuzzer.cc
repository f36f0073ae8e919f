// Fuzz target: a checkpoint's OLDEX state (the server restores these from its store).  Any
// bytes parsed as oldex.v1.OldexState must be refused by RestoreState with a status or give a
// delimiter that keeps working: it observes an example, ends an iteration and saves again.
#include <cstdint>

#include "common/oldex/state.h"
#include "tests/fuzz/fuzz_init.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  oldex::v1::OldexState message;
  if (!message.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto restored = oldex::context::RestoreState({}, message);
  if (!restored.ok()) return 0;
  oldex::context::Example e{"waving", {{"theta2_01", 10.0}, {"theta2_02", 20.0}}};
  (void)restored->Observe(e);
  (void)restored->EndIteration();
  (void)restored->Classify(e);
  (void)oldex::context::SaveState(*restored).SerializeAsString();
  return 0;
}
