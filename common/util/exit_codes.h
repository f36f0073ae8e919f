// exit_codes.h — the exit codes of every oldex command-line program (oldexctl's subcommands,
// oldex-robotd's), one table for all, printed by their --help.
#pragma once

namespace oldex::util {

enum ExitCode : int {
  kExitDone = 0,
  // The server refused a call (its message is printed), or the data cannot be used as asked.
  kExitRefused = 1,
  // Usage: a bad flag or argument, input that cannot be read or parsed (file:line:column),
  // output that cannot be written.
  kExitUsage = 2,
  // The server (or a device: a serial port) cannot be reached, did not answer in time, or ended
  // a stream that was being followed.
  kExitUnreachable = 3,
};

inline constexpr const char* kExitCodesHelp =
    "Exit codes: 0 done; 1 refused (the server refused a call, or the data cannot be used as "
    "asked); 2 usage (a bad flag or argument, input that cannot be read or parsed, output that "
    "cannot be written); 3 the server or device cannot be reached, did not answer in time, or went "
    "away.";

}  // namespace oldex::util
