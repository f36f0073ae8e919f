// experiment_command.h — `oldexctl experiment paper --out DIR`: reproduce the paper's
// experiments (§5.4–5.5) and write CSV data, gnuplot plots and a Markdown report side by side
// with the paper's figures.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

void AddExperimentCommand(CLI::App& app);

}  // namespace oldex::oldexctl
