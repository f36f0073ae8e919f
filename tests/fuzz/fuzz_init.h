// fuzz_init.h — included once by each fuzz target that parses protobuf: libprotobuf logs every
// malformed string it meets, which would drown libFuzzer's output.
#pragma once

#include <google/protobuf/stubs/logging.h>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}
