// grpc_status.h — absl::Status (below the RPC boundary) to grpc::Status (at it).  The codes
// are the same numbers; the message goes to the client unchanged.
#pragma once

#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "server/redirect.h"

namespace oldex::server {

// A session served by another server keeps its owner's address in the details, for the
// RedirectToOwner interceptor (redirect.h).
inline grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  if (auto owner = OwnerOf(s)) {
    return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()),
                        OwnerDetails(*owner));
  }
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

// NotReady answers calls that arrive while the server is still loading its sessions.
inline absl::Status NotReadyStatus() {
  return absl::UnavailableError("the server is starting; retry shortly");
}
inline grpc::Status NotReady() { return ToGrpc(NotReadyStatus()); }

}  // namespace oldex::server
