// connection.h — how a command-line client (oldexctl, oldex-web) names the oldex-server it
// talks to and how it secures the channel: the same flags and environment variables for
// every client (docs/security.md).
//
//   --server HOST:PORT     else $OLDEX_SERVER, else 127.0.0.1:50051
//   --tls-ca/--tls-cert/--tls-key FILE   else $OLDEX_TLS_CA/$OLDEX_TLS_CERT/$OLDEX_TLS_KEY
//   --tls-server-name NAME, --token-file FILE (else $OLDEX_TOKEN), --allow-insecure, --timeout S
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "common/net/call.h"
#include "common/net/channel.h"

namespace oldex::client {

struct ServerConnection {
  std::string server;   // "" = $OLDEX_SERVER or 127.0.0.1:50051
  double timeout = 10;  // seconds per call
  net::ClientSecurity security;
  std::string token_file;
  // Set: send exactly this token (the console's writes send the user's), never the file's or
  // $OLDEX_TOKEN; "" sends none.
  std::optional<std::string> token;
  // Channels for calls that stay open (the console's event streams): a keepalive ping after
  // 310 s without traffic (the server accepts one per 5 min) notices a connection that died
  // silently, and reconnects are tried within 2 s instead of gRPC's backoff of up to 120 s.
  bool long_lived = false;

  // Address: the server to dial, as the rules above say.
  std::string Address() const;
  // Security: the TLS files and token from the flags, else the environment (`token` first).
  // NOT_FOUND or INVALID_ARGUMENT for a token file that cannot be read or is empty.
  absl::StatusOr<net::ClientSecurity> Security() const;
  // Open: a channel to `target` with Security() (net::OpenChannel's errors name the file).
  absl::StatusOr<std::shared_ptr<grpc::Channel>> Open(const std::string& target) const;
  // Opener: Open, for net::FollowRedirect.  REQUIRES: *this outlives the opener.
  net::ChannelOpener Opener() const;
};

// AddConnectionFlags registers the flags above on `command`, writing into `connection`.
void AddConnectionFlags(CLI::App* command, ServerConnection& connection);

}  // namespace oldex::client
