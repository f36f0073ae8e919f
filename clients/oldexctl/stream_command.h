// stream_command.h — `oldexctl stream stagger|sea`: benchmark streams with known change points
// (common/experiments/streams.h) as CSV, ready for `oldexctl replay`.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

void AddStreamCommand(CLI::App& app);

}  // namespace oldex::oldexctl
