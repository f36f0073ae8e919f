// svg.h — a tree's picture for the page: its Graphviz DOT laid out by Graphviz's `dot`.
#pragma once

#include <chrono>
#include <string>

#include "absl/status/statusor.h"

namespace oldex::web {

// DotToSvg runs `dot -Tsvg` on `dot` and returns what it writes.  REQUIRES: SIGPIPE ignored (a
// `dot` that exits before reading everything would otherwise kill the caller; oldex-web's main
// ignores it).  UNAVAILABLE when Graphviz is
// not installed, DEADLINE_EXCEEDED (the process killed) after `timeout`, INTERNAL with its
// error output when it fails.
absl::StatusOr<std::string> DotToSvg(const std::string& dot, std::chrono::milliseconds timeout);

}  // namespace oldex::web
