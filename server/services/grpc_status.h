// grpc_status.h — absl::Status (below the RPC boundary) to grpc::Status (at it).  The codes
// are the same numbers; the message goes to the client unchanged.
#pragma once

#include <grpcpp/support/server_interceptor.h>
#include <grpcpp/support/status.h>

#include <memory>

#include "absl/status/status.h"

namespace oldex::server {

// ToGrpc: a session served by another server (OwnedElsewhere, server/sessions/redirect.h)
// keeps its owner's address in the status's details, for RedirectToOwner.
grpc::Status ToGrpc(const absl::Status& s);

// RedirectToOwner: the interceptor that moves the address ToGrpc put in a status's details
// into the trailing metadata `oldex-owner: HOST:PORT` (net::kOwnerMetadata), so that every
// client reads it in one place.
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RedirectToOwner();

// NotReady answers calls that arrive while the server is still loading its sessions.
inline absl::Status NotReadyStatus() {
  return absl::UnavailableError("the server is starting; retry shortly");
}
inline grpc::Status NotReady() { return ToGrpc(NotReadyStatus()); }

}  // namespace oldex::server
