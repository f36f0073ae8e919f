// tls.h — certificate checks and a TLS probe, so that a TLS problem is reported as what it is
// (an expired certificate, an untrusted one, a key that does not match, a server that wants a
// client certificate) rather than as gRPC's "failed to connect to all addresses".
//
// Every function reads files and may open one TCP connection; none keeps state.  Errors:
// NOT_FOUND for a file that cannot be read, INVALID_ARGUMENT for a file that is not what it
// should be, FAILED_PRECONDITION for a certificate outside its validity period.
#pragma once

#include <chrono>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace oldex::net {

// ReadFile: a whole (small) file, e.g. a PEM file or a token; NOT_FOUND names the file.
absl::StatusOr<std::string> ReadFile(const std::string& path, const std::string& what);

// WriteSecretFile: `text` into `path`, replacing it, readable by its owner only (mode 0600),
// synced before OK.  UNAVAILABLE naming the file otherwise.
absl::Status WriteSecretFile(const std::string& path, const std::string& text);

// CheckCertificate: `path` holds at least one PEM certificate and the first is valid at `now`
// (a clear FAILED_PRECONDITION "… expired on 2026-01-01 00:00:00 UTC" otherwise).
absl::Status CheckCertificate(
    const std::string& path, const std::string& what,
    std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

// CheckKeyPair: `key_path` holds the PEM private key of the certificate in `cert_path`.
absl::Status CheckKeyPair(const std::string& cert_path, const std::string& key_path);

// ProbeTls connects to `target` (HOST:PORT), performs a TLS handshake that trusts the
// certificates in `ca_path`, checks the certificate's name against `server_name` (the host
// when empty) and offers the client certificate `cert_path`/`key_path` if given.  OK when the
// handshake and verification succeed; otherwise UNAVAILABLE with what went wrong, e.g.
// "the server's certificate is not trusted by ca.pem: certificate has expired (CN=oldex,
// valid until …)".  For diagnosis after a failed call; not on any call's path.
absl::Status ProbeTls(const std::string& target, const std::string& ca_path,
                      const std::string& server_name, const std::string& cert_path,
                      const std::string& key_path, std::chrono::milliseconds timeout);

// SpeaksTls: a TLS handshake (verifying nothing) with `target` succeeds — a plaintext client
// failed against a TLS server.
bool SpeaksTls(const std::string& target, std::chrono::milliseconds timeout);

// IsLoopback: `target` (HOST:PORT, [V6]:PORT, unix:PATH, or a bare host) stays on this host.
bool IsLoopback(const std::string& target);

}  // namespace oldex::net
