#include "clients/oldexctl/server_commands.h"

namespace oldex::oldexctl {

void AddServerCommands(CLI::App& app) {
  AddSessionCommands(app);
  AddContextCommands(app);
  AddClassifyCommand(app);
  AddRobotCommands(app);
  AddTokenCommands(app);  // --help lists them in this order
}

}  // namespace oldex::oldexctl
