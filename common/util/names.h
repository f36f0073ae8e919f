// names.h — the rule for the names oldex's parts exchange: session names and robot ids are
// [A-Za-z0-9_.-]{1,64}.  The server enforces it; clients check it before they dial.
#pragma once

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace oldex::util {

inline bool IsNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}

// ValidateName: INVALID_ARGUMENT naming `what` ("session name", "robot id") if `name` breaks
// the rule.
inline absl::Status ValidateName(std::string_view what, std::string_view name) {
  if (name.empty()) return absl::InvalidArgumentError(absl::StrCat(std::string(what), " is empty"));
  if (name.size() > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(what), " is ", name.size(), " bytes; at most 64"));
  }
  for (char c : name) {
    if (!IsNameChar(c)) {
      return absl::InvalidArgumentError(absl::StrCat(std::string(what), " '", std::string(name),
                                                     "' has a character outside [A-Za-z0-9_.-]"));
    }
  }
  return absl::OkStatus();
}

}  // namespace oldex::util
