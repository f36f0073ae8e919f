// replay_main.cc — runs a fuzz target's LLVMFuzzerTestOneInput on files, without libFuzzer, so
// that the committed corpus (tests/fuzz/corpus) is a regression test under plain ctest, in any
// build and with any compiler.
//   fuzz_replay_TARGET FILE_OR_DIR...
// Exit 0 when every input ran and every seed (a file not named regression-*: those are inputs
// that once crashed, and may be refused) was accepted (fuzz_check.h); 1 when a seed was
// refused; a failed property aborts.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE_OR_DIR...\n", argv[0]);
    return 2;
  }
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        if (e.is_regular_file()) inputs.push_back(e.path());
      }
    } else if (std::filesystem::is_regular_file(p)) {
      inputs.push_back(p);
    } else {
      std::fprintf(stderr, "%s: no such file or directory\n", argv[i]);
      return 2;
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "no inputs in %s\n", argv[1]);
    return 2;
  }
  int refused = 0;
  for (const auto& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const int before = FuzzAcceptedCount();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const bool accepted = FuzzAcceptedCount() > before;
    const bool seed = p.filename().string().rfind("regression-", 0) != 0;
    std::fprintf(stderr, "%s (%zu bytes): %s\n", p.c_str(), bytes.size(),
                 accepted ? "accepted"
                 : seed   ? "REFUSED, but it is a seed"
                          : "refused");
    refused += seed && !accepted;
  }
  std::printf("%zu inputs ran, %d seeds refused\n", inputs.size(), refused);
  return refused ? 1 : 0;
}
