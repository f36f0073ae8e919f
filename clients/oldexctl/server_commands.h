// server_commands.h — the oldexctl subcommands that talk to oldex-server over gRPC:
// sessions, session, contexts, tree, diff, events, export, import, delete.
//
// The server is --server HOST:PORT, else $OLDEX_SERVER, else 127.0.0.1:50051.  Output is a
// human-readable table, or JSON (protobuf's JSON mapping) with `-o json`.  Exit codes: 0 done,
// 1 the server refused the request (its status and message are printed), 2 bad usage, 3 the
// server cannot be reached.
#pragma once

#include "CLI/CLI.hpp"

namespace oldex::oldexctl {

void AddServerCommands(CLI::App& app);

}  // namespace oldex::oldexctl
