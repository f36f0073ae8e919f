// cli_checks.h — CLI11 validators the programs share.
#pragma once

#include <cstdlib>
#include <string>

#include "CLI/CLI.hpp"

namespace oldex::util {

// NumberIn accepts a number from lo to hi.  CLI::Range lets "nan" through (every comparison with
// NaN is false), and a NaN flag then fell back to a default or was ignored without a word.
inline CLI::Validator NumberIn(double lo, double hi) {
  const std::string range = CLI::detail::to_string(lo) + " to " + CLI::detail::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end != '\0' || !(v >= lo && v <= hi)) {
          return "must be a number from " + range + ", not " + s;
        }
        return "";
      },
      range);
}

}  // namespace oldex::util
