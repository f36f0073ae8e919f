// redirect.h — a session served by another server (several servers on one shared store,
// docs/server.md "Several servers").
//
// Below the RPC boundary a session served elsewhere is an absl::Status FAILED_PRECONDITION
// carrying the owner's address (OwnedElsewhere).  At the boundary, ToGrpc and the
// RedirectToOwner interceptor (server/services/grpc_status.h) move the address into the
// trailing metadata `oldex-owner: HOST:PORT` that clients read and follow (common/net/call.h).
#pragma once

#include <optional>
#include <string>

#include "absl/status/status.h"

namespace oldex::server {

// OwnedElsewhere: `session` is served by the server at `address`.
absl::Status OwnedElsewhere(const std::string& session, const std::string& address);
// OwnerOf returns the address an OwnedElsewhere status carries.
std::optional<std::string> OwnerOf(const absl::Status& status);

}  // namespace oldex::server
