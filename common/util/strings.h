// strings.h — small std::string_view helpers.  Debian's abseil is built with its own
// absl::string_view (not std::string_view), so its Strip/Lower helpers do not take ours.
#pragma once

#include <cctype>
#include <string>
#include <string_view>

namespace oldex::util {

inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// Trim returns `s` without leading and trailing blanks.
inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

// ToLower returns an ASCII-lower-cased copy of `s`.
inline std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace oldex::util
