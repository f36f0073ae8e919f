#include "common/iti/sort_keys.h"

#include <algorithm>
#include <array>
#include <bit>
#include <memory>
#include <utility>

namespace oldex::iti::internal {
namespace {

// OrderBits maps a value (not NaN) to an unsigned integer in the same order, -0 and +0 to the
// same one (they compare equal).
std::uint64_t OrderBits(double v) {
  const std::uint64_t u = std::bit_cast<std::uint64_t>(v == 0 ? 0.0 : v);
  return (u >> 63) != 0 ? ~u : u | (std::uint64_t{1} << 63);
}

}  // namespace

// The class is the minor key, so its bytes go first; each pass is stable.
void SortKeys(std::span<SortKey> keys) {
  constexpr std::size_t kRadixFrom = 256;  // below this many keys, std::sort is faster
  if (keys.size() < kRadixFrom) return std::sort(keys.begin(), keys.end());
  constexpr int kDigits = 8 + 4;  // 8 value bytes, then (from 8) 4 class bytes
  std::array<std::array<std::uint32_t, 256>, kDigits> counts{};
  auto digit = [](const SortKey& k, int d) -> std::uint32_t {
    const std::uint64_t bits = d < 8 ? OrderBits(k.value) >> (8 * d) : k.cls >> (8 * (d - 8));
    return static_cast<std::uint32_t>(bits & 0xff);
  };
  for (const SortKey& k : keys) {
    const std::uint64_t bits = OrderBits(k.value);
    for (int d = 0; d < 8; ++d) ++counts[d][(bits >> (8 * d)) & 0xff];
    for (int d = 8; d < kDigits; ++d) ++counts[d][(k.cls >> (8 * (d - 8))) & 0xff];
  }
  // Passes alternate between the keys and a buffer (not zero-filled: every slot is written).
  const std::size_t n = keys.size();
  std::unique_ptr<SortKey[]> buffer(new SortKey[n]);
  SortKey* from = keys.data();
  SortKey* to = buffer.get();
  for (int d : {8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 6, 7}) {
    std::array<std::uint32_t, 256>& c = counts[d];
    if (c[digit(from[0], d)] == n) continue;  // every key has this byte
    std::uint32_t at = 0;
    for (std::uint32_t& x : c) at += std::exchange(x, at);
    for (std::size_t i = 0; i < n; ++i) to[c[digit(from[i], d)]++] = from[i];
    std::swap(from, to);
  }
  if (from != keys.data()) std::copy(from, from + n, keys.data());
}

void MergeRuns(std::vector<SortKey>& keys, std::vector<std::size_t>& ends,
               std::vector<SortKey>& scratch) {
  if (ends.size() <= 1) return;  // one run is sorted already
  scratch.resize(keys.size());
  while (ends.size() > 1) {
    std::size_t begin = 0, runs = 0;
    for (std::size_t r = 0; r < ends.size(); r += 2) {
      const std::size_t mid = ends[r], end = r + 1 < ends.size() ? ends[r + 1] : mid;
      std::merge(keys.begin() + static_cast<std::ptrdiff_t>(begin),
                 keys.begin() + static_cast<std::ptrdiff_t>(mid),
                 keys.begin() + static_cast<std::ptrdiff_t>(mid),
                 keys.begin() + static_cast<std::ptrdiff_t>(end),
                 scratch.begin() + static_cast<std::ptrdiff_t>(begin));
      ends[runs++] = end;
      begin = end;
    }
    ends.resize(runs);
    keys.swap(scratch);
  }
}

}  // namespace oldex::iti::internal
