#include "server/services/grpc_status.h"

#include <optional>
#include <string>
#include <utility>

#include "common/net/call.h"
#include "server/sessions/redirect.h"

namespace oldex::server {
namespace {

constexpr char kDetailsPrefix[] = "oldex-owner=";

// SplitOwner: `status` without the owner's address ToGrpc put in its details, and that address
// (nothing if it names none).
std::pair<grpc::Status, std::optional<std::string>> SplitOwner(const grpc::Status& status) {
  if (!NamesOwner(status)) return {status, std::nullopt};
  return {grpc::Status(status.error_code(), status.error_message()),
          status.error_details().substr(sizeof kDetailsPrefix - 1)};
}

class Redirect final : public grpc::experimental::Interceptor {
 public:
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      auto [bare, owner] = SplitOwner(methods->GetSendStatus());
      if (owner) {
        methods->GetSendTrailingMetadata()->emplace(net::kOwnerMetadata, *std::move(owner));
        methods->ModifySendStatus(bare);
      }
    }
    methods->Proceed();
  }
};

class RedirectFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return ReportsItself(info->method()) ? nullptr : new Redirect;
  }
};

}  // namespace

bool NamesOwner(const grpc::Status& status) {
  return status.error_details().starts_with(kDetailsPrefix);
}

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

grpc::Status OwnerIntoTrailer(const grpc::Status& status, grpc::ServerContextBase& context) {
  auto [bare, owner] = SplitOwner(status);
  if (owner) context.AddTrailingMetadata(net::kOwnerMetadata, *owner);
  return bare;
}

bool ReportsItself(std::string_view method) {
  return method == kStreamTrainMethod || method == kRobotLinkMethod;
}

}  // namespace oldex::server
