// simulate_command.h — `oldexctl simulate`: the paper's behaviour data as CSV (see
// common/experiments/simulator.h), ready for `oldexctl replay` or any other tool.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

void AddSimulateCommand(CLI::App& app);

}  // namespace oldex::oldexctl
