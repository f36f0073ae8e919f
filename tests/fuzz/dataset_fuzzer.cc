// Fuzz target: the CSV, ARFF and C4.5 readers.  The input is written to a file as CSV and as
// ARFF and read; and split at its first NUL byte into a C4.5 names file and a data file (no
// NUL: the whole input is the names file, with empty data) and read as C4.5.  Every outcome
// must be a dataset or a status; property: every instance of a dataset read fits its schema.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "common/dataset/dataset.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

std::string Scratch(const char* ext) { return "/tmp/oldex_fuzz_" + std::to_string(getpid()) + ext; }

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

void Check(const absl::StatusOr<oldex::dataset::Dataset>& d) {
  if (!d.ok()) return;
  FuzzAccepted();
  for (const oldex::iti::Instance& x : d->instances) {
    FuzzRequire(oldex::iti::ValidateInstance(d->schema, x).ok(),
                "every instance read fits the schema read");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  for (const char* ext : {".csv", ".arff"}) {
    const std::string path = Scratch(ext);
    Write(path, bytes);
    Check(oldex::dataset::ReadDataset(path, {}));
    std::remove(path.c_str());
  }
  const std::size_t nul = bytes.find('\0');
  const std::string names = Scratch(".names"), rows = Scratch(".data");
  Write(names, bytes.substr(0, nul));
  Write(rows, nul == std::string::npos ? "" : bytes.substr(nul + 1));
  oldex::dataset::ReadOptions c45;
  c45.names_path = names;
  Check(oldex::dataset::ReadDataset(rows, c45));
  std::remove(names.c_str());
  std::remove(rows.c_str());
  return 0;
}
