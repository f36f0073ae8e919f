// redirect.h — telling a client which server serves a session (several servers on one shared
// store, docs/server.md "Several servers").
//
// Below the RPC boundary a session served elsewhere is an absl::Status FAILED_PRECONDITION
// carrying the owner's address (OwnedElsewhere).  ToGrpc (grpc_status.h) keeps the address in
// the status's details, and the RedirectToOwner interceptor moves it into the trailing
// metadata `oldex-owner: HOST:PORT` that clients read (clients/…, robotd follow it).
#pragma once

#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "common/net/call.h"

namespace oldex::server {

// OwnedElsewhere: `session` is served by the server at `address`.
absl::Status OwnedElsewhere(const std::string& session, const std::string& address);
// OwnerOf returns the address an OwnedElsewhere status carries.
std::optional<std::string> OwnerOf(const absl::Status& status);

// The status details that carry the address through grpc::Status.
std::string OwnerDetails(const std::string& address);

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RedirectToOwner();

}  // namespace oldex::server
