// command_error.h — how an oldexctl subcommand fails: it throws CommandError, and RunCommand
// prints "oldexctl: error: <message>" on stderr and exits with the error's code
// (1 for bad data or I/O, 2 for bad usage).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

namespace oldex::oldexctl {

struct CommandError {
  std::string message;
  int exit_code = 1;
};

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
