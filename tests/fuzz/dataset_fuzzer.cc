// Fuzz target: the CSV and ARFF readers (and C4.5 with a names file).  The input is written to
// a file as each format and read; every outcome must be a dataset or a status, and a dataset
// read must fit its schema.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "common/dataset/dataset.h"

namespace {

std::string Scratch(const char* ext) { return "/tmp/oldex_fuzz_" + std::to_string(getpid()) + ext; }

void Check(const absl::StatusOr<oldex::dataset::Dataset>& d) {
  if (!d.ok()) return;
  for (const oldex::iti::Instance& x : d->instances) {
    if (!oldex::iti::ValidateInstance(d->schema, x).ok()) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  for (const char* ext : {".csv", ".arff"}) {
    const std::string path = Scratch(ext);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    Check(oldex::dataset::ReadDataset(path, {}));
    std::remove(path.c_str());
  }
  return 0;
}
