// sort_keys.h (internal) — an instance's (value, class) for one attribute, with its id, and the
// two ways a build orders them: sorting a node's keys once, and merging sorted runs of them.
//
// A build carries a node's instances as keys sorted by (value, class), one list per attribute
// slot (SlotKeys): the node's value counts are read from them in order, and the children's
// lists are partitioned from them in order, with no look-up in the column store per instance
// and level.  Leaves keep ids only (Node::sorted in incremental_tree.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/iti/inducer.h"
#include "common/iti/schema.h"

namespace oldex::iti::internal {

struct SortKey {
  double value;  // never missing (NaN)
  ClassId cls;
  InstanceId id;
};

// The order of a node's keys: by value, then by class; the id takes no part.
inline bool operator<(const SortKey& a, const SortKey& b) {
  return a.value < b.value || (a.value == b.value && a.cls < b.cls);
}

using SlotKeys = std::vector<std::vector<SortKey>>;  // per slot

// SortKeys sorts `keys` by operator< (keys equal under it end in no particular order), in
// O(n) for large n: a least-significant-digit radix sort, a byte at a time, that skips every
// byte all the keys share.  -0 and +0 are one value, as operator< has them.
void SortKeys(std::span<SortKey> keys);

// MergeRuns sorts `keys`, made of sorted runs ending at `ends`, by merging neighbouring runs
// pairwise: ⌈log2 runs⌉ passes.  `ends` and `scratch` are working space.
void MergeRuns(std::vector<SortKey>& keys, std::vector<std::size_t>& ends,
               std::vector<SortKey>& scratch);

}  // namespace oldex::iti::internal
