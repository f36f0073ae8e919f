// replay_command.h — `oldexctl replay FILE.csv`: run OLDEX over any CSV stream and print its
// context events as JSON lines, then a summary line.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

void AddReplayCommand(CLI::App& app);

}  // namespace oldex::oldexctl
