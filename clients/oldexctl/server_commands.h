// server_commands.h — the oldexctl subcommands that talk to oldex-server over gRPC, one file
// per group: sessions, create, session, export, import, delete (session_commands.cc);
// contexts, tree, diff, events (context_commands.cc); classify (classify_command.cc); robots
// and chain (robot_commands.cc); token (token_commands.cc).  What they share: server_call.h.
//
// The server is --server HOST:PORT, else $OLDEX_SERVER, else 127.0.0.1:50051.  Output is a
// human-readable table, or JSON (protobuf's JSON mapping) with `-o json`.  Exit codes: 0 done,
// 1 the server refused the request (its status and message are printed), 2 bad usage, 3 the
// server cannot be reached.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

// AddServerCommands adds every group below to `app`.
void AddServerCommands(CLI::App& app);

void AddSessionCommands(CLI::App& app);
void AddContextCommands(CLI::App& app);
void AddClassifyCommand(CLI::App& app);
void AddRobotCommands(CLI::App& app);
void AddTokenCommands(CLI::App& app);

}  // namespace oldex::oldexctl
