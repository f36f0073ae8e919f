// oldex-web — the web console: sessions, context timelines, trees, robots, chains and
// classification of an oldex-server, live in a browser (docs/web.md).
#include <signal.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <thread>

#include "clients/common/connection.h"
#include "clients/web/gateway.h"
#include "clients/web/json.h"
#include "common/util/exit_codes.h"

int main(int argc, char** argv) {
  CLI::App app{
      "oldex-web: the web console of an oldex-server.  Serves one page (sessions, context "
      "timelines, trees, robots, chains, classification) and its JSON and event-stream API; "
      "prints 'listening on http://HOST:PORT'.  Reads use this gateway's own token "
      "(--token-file or $OLDEX_TOKEN); starting or stopping a chain needs the token the user "
      "pastes into the page."};
  std::string listen = "127.0.0.1:8080";
  bool verbose = false;
  oldex::web::GatewayOptions options;
  app.add_option("--listen", listen, "HOST:PORT to serve on; port 0 picks a free port")
      ->capture_default_str();
  oldex::client::AddConnectionFlags(&app, options.server);
  app.add_option("--tls-listen-cert", options.tls_cert_file,
                 "PEM certificate to serve HTTPS with (needed off loopback)");
  app.add_option("--tls-listen-key", options.tls_key_file, "PEM private key of --tls-listen-cert");
  app.add_flag("--allow-insecure-listen", options.allow_insecure,
               "serve plain HTTP off loopback (behind a proxy that terminates TLS)");
  app.add_flag("-v,--verbose", verbose, "log every request");
  app.set_version_flag("--version", oldex::web::kVersion);
  CLI11_PARSE(app, argc, argv);
  if (verbose) spdlog::set_level(spdlog::level::debug);

  // Signals are taken by one thread (sigwait); a peer that closes its connection is an error
  // on the write, not a SIGPIPE.
  signal(SIGPIPE, SIG_IGN);
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  oldex::web::Gateway gateway(options);
  const auto url = gateway.Bind(listen);
  if (!url.ok()) {
    std::fprintf(stderr, "oldex-web: %s\n", std::string(url.status().message()).c_str());
    return url.status().code() == absl::StatusCode::kInvalidArgument ||
                   url.status().code() == absl::StatusCode::kNotFound
               ? oldex::util::kExitUsage
               : 1;
  }
  spdlog::info("oldex-web for oldex-server at {}", options.server.Address());
  std::printf("listening on %s\n", url->c_str());
  std::fflush(stdout);
  std::thread stopper([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    spdlog::info("{}: stopping", sig == SIGTERM ? "SIGTERM" : "SIGINT");
    gateway.Stop();
  });
  gateway.Serve();
  // Serve also returns when the listener fails; wake the stopper then.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  return 0;
}
