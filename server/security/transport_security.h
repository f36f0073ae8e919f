// transport_security.h — the server's side of TLS (docs/security.md).
//
// Plaintext only on loopback: a server listening on any other address without a certificate
// refuses to start unless `allow_insecure` says so explicitly (a network that is trusted, or a
// proxy that terminates TLS in front of it).  With `client_ca_file` every client must present a
// certificate signed by it (mutual TLS).  Files are checked at start (readable, PEM, not
// expired, key matching), so a mistake stops the server with the file named.
#pragma once

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace oldex::server {

struct ServerTls {
  std::string cert_file;        // PEM certificate chain the server presents
  std::string key_file;         // its PEM private key
  std::string client_ca_file;   // PEM CA clients' certificates must chain to (mutual TLS)
  bool allow_insecure = false;  // plaintext on a non-loopback address
};

// ServerCredentials for listening on `listen` as `tls` says; INVALID_ARGUMENT / NOT_FOUND /
// FAILED_PRECONDITION naming the flag or file otherwise.  `description` says what was chosen
// ("TLS", "mutual TLS", "plaintext"), for the log.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(
    const std::string& listen, const ServerTls& tls, std::string& description);

}  // namespace oldex::server
