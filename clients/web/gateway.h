// gateway.h — oldex-web: the web console's HTTP server, a gRPC client of oldex-server.
//
// It serves the page (assets embedded in the binary), a JSON API mapped from the API's
// messages by protobuf's JSON mapping, and each session's events as Server-Sent Events
// (docs/web.md lists the routes).  Reads go over one channel with the gateway's own
// credentials (--token-file / $OLDEX_TOKEN); a chain is started or stopped only with the token
// the page sends (`Authorization: Bearer …`), on a channel opened for it: without one the page
// is read-only.  Every call follows a redirect to the server that serves its session.
//
// Thread safety: Stop may be called from any thread (a signal handler's thread); the rest
// from the thread that made the Gateway.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "clients/common/connection.h"

namespace httplib {
class Server;
}

namespace oldex::web {

struct GatewayOptions {
  client::ServerConnection server;
  std::string tls_cert_file;  // serve HTTPS with this certificate and key; required off loopback
  std::string tls_key_file;
  bool allow_insecure = false;  // plain HTTP off loopback (behind a proxy that terminates TLS)
};

class Gateway {
 public:
  explicit Gateway(GatewayOptions options);
  ~Gateway();

  // Bind listens on HOST:PORT (port 0 picks one) and returns the URL it serves
  // ("http://127.0.0.1:8080").  INVALID_ARGUMENT for a bad address, plain HTTP off loopback
  // without allow_insecure, or bad TLS files; UNAVAILABLE when the port cannot be bound.
  absl::StatusOr<std::string> Bind(const std::string& listen);
  // Serve answers requests until Stop.
  void Serve();
  void Stop();

 private:
  void Route();

  GatewayOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> serving_{false};
  std::atomic<int> streams_{0};  // event streams open
};

}  // namespace oldex::web
