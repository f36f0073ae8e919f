// channel.h — how every oldex client (oldexctl, robotd, loadgen) opens its channel to an
// oldex-server: plaintext or TLS (mutual TLS with a client certificate), and a token sent on
// every call (docs/security.md).
//
// Rules, the same for every client:
//  - With `ca_file` the channel is TLS and trusts exactly those certificates; `cert_file` and
//    `key_file` (both or neither) add a client certificate for servers that require one.
//  - A token is never sent in plaintext to another host: a token without TLS to a non-loopback
//    target is refused unless `allow_insecure` says so explicitly.
//  - Files are checked when the channel is opened (readable, PEM, not expired, key matching
//    the certificate), so a mistake is reported before the first call, by file.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace oldex::net {

struct ClientSecurity {
  std::string ca_file;      // PEM roots the server's certificate must chain to; empty: plaintext
  std::string cert_file;    // PEM client certificate (mutual TLS)
  std::string key_file;     // its PEM private key
  std::string server_name;  // the name the server's certificate must carry; empty: the host
  std::string token;        // sent as "authorization: Bearer TOKEN"; empty: none
  bool allow_insecure = false;  // a token over plaintext to a non-loopback host
};

// CheckTarget: INVALID_ARGUMENT for a `target` that gRPC would misread or never reach: empty,
// or HOST:PORT whose port is not a number in 1-65535 (gRPC wraps 99999 to 34463).  Targets with
// a scheme (dns:///…, unix:…, ipv6 in brackets with a port) are checked only for the port.
absl::Status CheckTarget(const std::string& target);

// OpenChannel: a channel to `target` secured as `security` says.  INVALID_ARGUMENT /
// NOT_FOUND / FAILED_PRECONDITION for a bad target (CheckTarget), file or combination, naming it.
absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(
    const std::string& target, const ClientSecurity& security,
    const grpc::ChannelArguments& arguments = grpc::ChannelArguments());

// ExplainFailure: for a call on such a channel that failed with `status`, a message saying
// why when it is a TLS problem (untrusted or expired server certificate, wrong name, a client
// certificate required or refused); otherwise the status's own message.  It probes the server
// once for a TLS failure, so call it only on the error path.
std::string ExplainFailure(const std::string& target, const ClientSecurity& security,
                           const grpc::Status& status);

// TokenFrom: the token in `file` (surrounding whitespace removed), else in the environment
// variable `env`, else "".  NOT_FOUND for an unreadable file, INVALID_ARGUMENT for an empty
// one.
absl::StatusOr<std::string> TokenFrom(const std::string& file, const char* env);

}  // namespace oldex::net
