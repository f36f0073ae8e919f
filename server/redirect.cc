#include "server/redirect.h"

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"

namespace oldex::server {
namespace {

constexpr char kPayloadUrl[] = "type.oldex.dev/owner";
constexpr char kDetailsPrefix[] = "oldex-owner=";

class Redirect final : public grpc::experimental::Interceptor {
 public:
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status st = methods->GetSendStatus();
      const std::string& details = st.error_details();
      if (details.rfind(kDetailsPrefix, 0) == 0) {
        methods->GetSendTrailingMetadata()->emplace(net::kOwnerMetadata,
                                                    details.substr(sizeof kDetailsPrefix - 1));
        methods->ModifySendStatus(grpc::Status(st.error_code(), st.error_message()));
      }
    }
    methods->Proceed();
  }
};

class RedirectFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo*) override {
    return new Redirect;
  }
};

}  // namespace

absl::Status OwnedElsewhere(const std::string& session, const std::string& address) {
  absl::Status s = absl::FailedPreconditionError(
      absl::StrCat("session '", session, "' is served by the oldex-server at ", address,
                   " (trailing metadata ", net::kOwnerMetadata, "); send its calls there"));
  s.SetPayload(kPayloadUrl, absl::Cord(address));
  return s;
}

std::optional<std::string> OwnerOf(const absl::Status& status) {
  auto p = status.GetPayload(kPayloadUrl);
  if (!p) return std::nullopt;
  return std::string(*p);
}

std::string OwnerDetails(const std::string& address) { return kDetailsPrefix + address; }

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RedirectToOwner() {
  return std::make_unique<RedirectFactory>();
}

}  // namespace oldex::server
