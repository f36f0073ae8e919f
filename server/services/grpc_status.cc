#include "server/services/grpc_status.h"

#include <string>

#include "common/net/call.h"
#include "server/sessions/redirect.h"

namespace oldex::server {
namespace {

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

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  if (auto owner = OwnerOf(s)) {
    return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()),
                        kDetailsPrefix + *owner);
  }
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RedirectToOwner() {
  return std::make_unique<RedirectFactory>();
}

}  // namespace oldex::server
