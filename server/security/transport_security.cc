#include "server/security/transport_security.h"

#include <grpcpp/security/server_credentials.h>

#include "absl/strings/str_cat.h"
#include "common/net/tls.h"

namespace oldex::server {

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(
    const std::string& listen, const ServerTls& tls, std::string& description) {
  if (tls.cert_file.empty() != tls.key_file.empty()) {
    return absl::InvalidArgumentError("TLS needs both --tls-cert and --tls-key (one is missing)");
  }
  if (tls.cert_file.empty()) {
    if (!tls.client_ca_file.empty()) {
      return absl::InvalidArgumentError(
          "--tls-client-ca needs --tls-cert and --tls-key: mutual TLS is TLS first");
    }
    if (!net::IsLoopback(listen) && !tls.allow_insecure) {
      return absl::InvalidArgumentError(
          absl::StrCat("refusing to serve plaintext on ", listen,
                       ", which is not a loopback address: give --tls-cert and --tls-key, or "
                       "--allow-insecure when the network is trusted or a proxy terminates TLS"));
    }
    description = "plaintext";
    return grpc::InsecureServerCredentials();
  }
  for (const auto& [file, what] : {std::pair{tls.cert_file, "server certificate"},
                                   std::pair{tls.client_ca_file, "client CA certificate"}}) {
    if (file.empty()) continue;
    if (auto s = net::CheckCertificate(file, what); !s.ok()) return s;
  }
  if (auto s = net::CheckKeyPair(tls.cert_file, tls.key_file); !s.ok()) return s;
  auto cert = net::ReadFile(tls.cert_file, "server certificate");
  auto key = net::ReadFile(tls.key_file, "private key");
  if (!cert.ok()) return cert.status();
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions o(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  o.pem_key_cert_pairs.push_back({*key, *cert});
  description = "TLS";
  if (!tls.client_ca_file.empty()) {
    auto roots = net::ReadFile(tls.client_ca_file, "client CA certificate");
    if (!roots.ok()) return roots.status();
    o.pem_root_certs = *roots;
    o.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
    description = "mutual TLS";
  }
  return grpc::SslServerCredentials(o);
}

}  // namespace oldex::server
