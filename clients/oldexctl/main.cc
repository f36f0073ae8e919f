// oldexctl — the oldex admin CLI and offline tools.  `oldexctl --help` lists the commands.
#include <grpc/support/log.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "CLI/CLI.hpp"
#include "clients/oldexctl/experiment_command.h"
#include "clients/oldexctl/iti_command.h"
#include "clients/oldexctl/replay_command.h"
#include "clients/oldexctl/server_commands.h"
#include "clients/oldexctl/simulate_command.h"
#include "clients/oldexctl/stream_command.h"
#include "common/util/exit_codes.h"
#include "common/util/version.h"

namespace {

// gRPC's own log lines (a failed TLS handshake, a refused connection) would repeat, less
// clearly, what the commands report; GRPC_VERBOSITY=debug (or info, error) brings them back.
void QuietGrpcLog(gpr_log_func_args*) {}

}  // namespace

int main(int argc, char** argv) {
  if (!std::getenv("GRPC_VERBOSITY")) gpr_set_log_function(QuietGrpcLog);
  CLI::App app{
      "oldexctl: offline tools and administration for oldex (ITI decision trees and OLDEX "
      "context delimiting)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("oldexctl ") + oldex::util::kVersion);

  oldex::oldexctl::AddItiCommand(app);
  oldex::oldexctl::AddReplayCommand(app);
  oldex::oldexctl::AddSimulateCommand(app);
  oldex::oldexctl::AddStreamCommand(app);
  oldex::oldexctl::AddExperimentCommand(app);
  oldex::oldexctl::AddServerCommands(app);
  // After the subcommands: CLI11 copies a parent's footer into subcommands added later, and
  // each subcommand prints its own.
  app.footer(
      "The offline tools (iti, replay, simulate, stream, experiment) work on files.  The others\n"
      "talk to an oldex-server: --server HOST:PORT, else $OLDEX_SERVER, else 127.0.0.1:50051\n"
      "(TLS and tokens: --tls-ca, --token-file or $OLDEX_TLS_CA, $OLDEX_TOKEN; docs/security.md).\n"
      "`oldexctl COMMAND --help` says more.\n" +
      std::string(oldex::util::kExitCodesHelp));
  if (argc == 1) {  // no command: what there is to do, not only that something is missing
    std::fputs(app.help().c_str(), stderr);
    return oldex::util::kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2, as the commands' own do.
    return app.exit(e) == 0 ? oldex::util::kExitDone : oldex::util::kExitUsage;
  }
  return 0;
}
