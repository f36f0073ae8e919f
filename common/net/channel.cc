#include "common/net/channel.h"

#include <grpcpp/support/client_interceptor.h>

#include <charconv>
#include <cstdlib>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "common/net/tls.h"

namespace oldex::net {
namespace {

constexpr std::chrono::milliseconds kProbeTimeout{3000};

// BearerToken adds "authorization: Bearer TOKEN" to every call's initial metadata.  Call
// credentials would do the same, but gRPC sends those only over TLS, and a token on loopback
// plaintext is a supported setup.
class BearerToken : public grpc::experimental::Interceptor {
 public:
  explicit BearerToken(const std::string& value) : value_(value) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", value_});
    }
    methods->Proceed();
  }

 private:
  const std::string& value_;
};

class BearerTokenFactory : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerTokenFactory(std::string token) : value_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerToken(value_);
  }

 private:
  const std::string value_;  // outlives every interceptor: the channel owns the factory
};

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> Credentials(const std::string& target,
                                                                      const ClientSecurity& s) {
  if (s.cert_file.empty() != s.key_file.empty()) {
    return absl::InvalidArgumentError(
        "a client certificate needs both --tls-cert and --tls-key (only one was given)");
  }
  if (s.ca_file.empty()) {
    if (!s.cert_file.empty()) {
      return absl::InvalidArgumentError(
          "--tls-cert without --tls-ca: give the CA that signed the server's certificate");
    }
    if (!s.token.empty() && !IsLoopback(target) && !s.allow_insecure) {
      return absl::InvalidArgumentError(
          absl::StrCat("refusing to send a token in plaintext to ", target,
                       ": give --tls-ca (TLS), or --allow-insecure if the network is trusted"));
    }
    return grpc::InsecureChannelCredentials();
  }
  grpc::SslCredentialsOptions o;
  if (auto s1 = CheckCertificate(s.ca_file, "CA certificate"); !s1.ok()) return s1;
  auto roots = ReadFile(s.ca_file, "CA certificate");
  if (!roots.ok()) return roots.status();
  o.pem_root_certs = *roots;
  if (!s.cert_file.empty()) {
    if (auto s1 = CheckCertificate(s.cert_file, "client certificate"); !s1.ok()) return s1;
    if (auto s1 = CheckKeyPair(s.cert_file, s.key_file); !s1.ok()) return s1;
    auto cert = ReadFile(s.cert_file, "client certificate");
    auto key = ReadFile(s.key_file, "private key");
    if (!cert.ok()) return cert.status();
    if (!key.ok()) return key.status();
    o.pem_cert_chain = *cert;
    o.pem_private_key = *key;
  }
  return grpc::SslCredentials(o);
}

}  // namespace

absl::Status CheckTarget(const std::string& target) {
  if (target.empty()) return absl::InvalidArgumentError("the server address is empty (HOST:PORT)");
  if (target.starts_with("unix:") || target.starts_with("unix-abstract:")) return absl::OkStatus();
  std::string_view rest = target;
  if (const std::size_t scheme = rest.find(":///"); scheme != std::string_view::npos) {
    rest.remove_prefix(scheme + 4);
  }
  const std::size_t colon = rest.rfind(':');
  const std::size_t bracket = rest.rfind(']');
  if (colon == std::string_view::npos || (bracket != std::string_view::npos && colon < bracket)) {
    return absl::OkStatus();  // no port: gRPC's default (443) for a name it resolves
  }
  const std::string_view port = rest.substr(colon + 1);
  int value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value < 1 ||
      value > 65535) {
    return absl::InvalidArgumentError(absl::StrCat("server address '", target, "': the port '",
                                                   std::string(port),
                                                   "' is not a number from 1 to 65535"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(
    const std::string& target, const ClientSecurity& security,
    const grpc::ChannelArguments& arguments) {
  if (absl::Status s = CheckTarget(target); !s.ok()) return s;
  auto credentials = Credentials(target, security);
  if (!credentials.ok()) return credentials.status();
  grpc::ChannelArguments args = arguments;
  if (!security.server_name.empty()) args.SetSslTargetNameOverride(security.server_name);
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> creators;
  if (!security.token.empty()) {
    creators.push_back(std::make_unique<BearerTokenFactory>(security.token));
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(target, *credentials, args,
                                                                 std::move(creators));
}

std::string ExplainFailure(const std::string& target, const ClientSecurity& security,
                           const grpc::Status& status) {
  if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return status.error_message();
  if (security.ca_file.empty()) {
    if (SpeaksTls(target, kProbeTimeout)) {
      return absl::StrCat(target, " requires TLS: give --tls-ca (the CA of its certificate)");
    }
    return status.error_message();
  }
  const absl::Status probe = ProbeTls(target, security.ca_file, security.server_name,
                                      security.cert_file, security.key_file, kProbeTimeout);
  return probe.ok() ? status.error_message() : std::string(probe.message());
}

absl::StatusOr<std::string> TokenFrom(const std::string& file, const char* env) {
  if (!file.empty()) {
    auto text = ReadFile(file, "token file");
    if (!text.ok()) return text.status();
    std::string token(absl::StripAsciiWhitespace(*text));
    if (token.empty()) return absl::InvalidArgumentError("token file " + file + " is empty");
    return token;
  }
  if (const char* value = env ? std::getenv(env) : nullptr; value && *value) {
    return std::string(absl::StripAsciiWhitespace(value));
  }
  return std::string();
}

}  // namespace oldex::net
