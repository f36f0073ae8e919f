// offline_commands.h — oldex-robotd's subcommands that check one stage at a time, on recorded
// data or a robot on the bench: detect, render, emulate-rcb1, servo.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::robotd {

void AddOfflineCommands(CLI::App& app);

}  // namespace oldex::robotd
