// queries.h — sequences to classify, read from what a user gives: JSON (one
// oldex.v1.JointSequence, or one per line) or CSV with <joint>_<NN> columns (as `oldexctl
// simulate` writes; an empty cell or '?' is missing) and an optional `behavior` or `label`
// column for the expected label.  Shared by `oldexctl classify` and the web console.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "oldex/v1/sequence.pb.h"

namespace oldex::api {

// A sequence to classify and the label it is expected to get (empty = not known).
struct Query {
  std::string where;  // "NAME:LINE" (or NAME for one whole JSON sequence)
  v1::JointSequence sequence;
  std::string expected;
};

// ParseQueries reads `text`, named `name` in errors; it is JSON when `name` ends in .json or
// .jsonl or the text's first non-blank character is '{', CSV otherwise.  INVALID_ARGUMENT
// "NAME:LINE[:COLUMN]: what" for anything it cannot read, a CSV without <joint>_<NN> columns
// or without rows among them.
absl::StatusOr<std::vector<Query>> ParseQueries(std::string_view text, const std::string& name);

}  // namespace oldex::api
