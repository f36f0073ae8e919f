// command_error.h — how an oldexctl subcommand fails: it throws CommandError, and RunCommand
// prints "oldexctl: error: <message>" on stderr and exits with the error's code, one of
// common/util/exit_codes.h (kExitCodesHelp says them in every --help).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "common/util/exit_codes.h"

namespace oldex::oldexctl {

struct CommandError {
  std::string message;
  int exit_code = util::kExitRefused;
};

// UsageError: a CommandError for bad usage or input that cannot be read or parsed.
inline CommandError UsageError(std::string message) {
  return CommandError{std::move(message), util::kExitUsage};
}

// RunCommand calls `body`, turning a CommandError into the message and the exit status.
template <typename Body>
void RunCommand(const Body& body) {
  try {
    body();
  } catch (const CommandError& e) {
    std::cout.flush();
    std::fprintf(stderr, "oldexctl: error: %s\n", e.message.c_str());
    std::exit(e.exit_code);
  }
}

}  // namespace oldex::oldexctl
