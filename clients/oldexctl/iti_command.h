// iti_command.h — `oldexctl iti DATA`: train ITI on a data file, test it, write the tree.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

// AddItiCommand registers the `iti` subcommand on `app`; it runs when parsed.
void AddItiCommand(CLI::App& app);

}  // namespace oldex::oldexctl
