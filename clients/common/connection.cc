#include "clients/common/connection.h"

#include <cstdlib>

namespace oldex::client {
namespace {

// EnvOr: `value` if set, else the environment variable `env`, else "".
std::string EnvOr(const std::string& value, const char* env) {
  if (!value.empty()) return value;
  const char* v = std::getenv(env);
  return v ? v : "";
}

}  // namespace

std::string ServerConnection::Address() const {
  if (!server.empty()) return server;
  if (const char* env = std::getenv("OLDEX_SERVER"); env && *env) return env;
  return "127.0.0.1:50051";
}

absl::StatusOr<net::ClientSecurity> ServerConnection::Security() const {
  net::ClientSecurity s = security;
  s.ca_file = EnvOr(s.ca_file, "OLDEX_TLS_CA");
  s.cert_file = EnvOr(s.cert_file, "OLDEX_TLS_CERT");
  s.key_file = EnvOr(s.key_file, "OLDEX_TLS_KEY");
  if (token) {
    s.token = *token;
    return s;
  }
  absl::StatusOr<std::string> from_file = net::TokenFrom(token_file, "OLDEX_TOKEN");
  if (!from_file.ok()) return from_file.status();
  s.token = *std::move(from_file);
  return s;
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> ServerConnection::Open(
    const std::string& target) const {
  absl::StatusOr<net::ClientSecurity> s = Security();
  if (!s.ok()) return s.status();
  grpc::ChannelArguments a;
  a.SetMaxReceiveMessageSize(1 << 30);  // exports and trees can be large; the server's limit holds
  if (long_lived) {
    a.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 310 * 1000);
    a.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20 * 1000);
    a.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 500);
    a.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 500);
    a.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
  }
  return net::OpenChannel(target, *s, a);
}

net::ChannelOpener ServerConnection::Opener() const {
  return [this](const std::string& target) { return Open(target); };
}

void AddConnectionFlags(CLI::App* command, ServerConnection& c) {
  command->add_option("--server", c.server, "HOST:PORT (default $OLDEX_SERVER or 127.0.0.1:50051)");
  command->add_option("--timeout", c.timeout, "seconds per call")->capture_default_str();
  command->add_option(
      "--tls-ca", c.security.ca_file,
      "PEM CA of the server's certificate: connect with TLS (default $OLDEX_TLS_CA)");
  command->add_option(
      "--tls-cert", c.security.cert_file,
      "PEM client certificate, for servers that require one (default $OLDEX_TLS_CERT)");
  command->add_option("--tls-key", c.security.key_file,
                      "PEM private key of --tls-cert (default $OLDEX_TLS_KEY)");
  command->add_option("--tls-server-name", c.security.server_name,
                      "the name the server's certificate carries, when --server uses another");
  command->add_option("--token-file", c.token_file,
                      "file holding the token to send (default $OLDEX_TOKEN; docs/security.md)");
  command->add_flag("--allow-insecure", c.security.allow_insecure,
                    "send the token in plaintext to a non-loopback server");
}

}  // namespace oldex::client
