// Fuzz target: tree deserialization.  Any bytes parsed as oldex.v1.Tree must either be refused
// by iti::FromProto with a status or give a tree that classifies, renders and serialises back
// to the same message.
#include <cstdint>

#include "common/iti/render.h"
#include "common/iti/tree_proto.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_init.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  oldex::v1::Tree message;
  if (!message.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto tree = oldex::iti::FromProto(message);
  if (!tree.ok()) return 0;
  FuzzAccepted();
  oldex::iti::Instance x;
  x.values.assign(tree->schema().num_attributes(), 0.5);
  (void)tree->Classify(x);
  (void)oldex::iti::ToText(*tree);
  (void)oldex::iti::ToDot(*tree);
  // A tree read back serialises to a message that reads back to the same tree.
  auto again = oldex::iti::FromProto(oldex::iti::ToProto(*tree));
  FuzzRequire(again.ok() && *again == *tree, "a tree read back serialises to the same tree");
  return 0;
}
