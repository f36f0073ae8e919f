// oldex-robotd — the robot daemon's tools.  `oldex-robotd --help` lists the subcommands.
// The daemon itself (`run`: camera → sequences → server, commands → servos) is not here yet;
// the offline subcommands check each stage: detect, render, emulate-rcb1, servo.
#include <cstdio>

#include "CLI/CLI.hpp"
#include "robotd/offline_commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "oldex-robotd: the robot side of oldex — sticker landmarks from camera frames, joint "
      "angles, KHR-1 servos over RCB-1, and the virtual robot."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "oldex-robotd 0.1.0");
  oldex::robotd::AddOfflineCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return 0;
}
