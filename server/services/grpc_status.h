// grpc_status.h — absl::Status (below the RPC boundary) to grpc::Status (at it).  The codes
// are the same numbers; the message goes to the client unchanged.
#pragma once

#include <grpcpp/support/server_interceptor.h>
#include <grpcpp/support/status.h>

#include <memory>
#include <string_view>

#include "absl/status/status.h"

namespace oldex::server {

// ToGrpc: a session served by another server (OwnedElsewhere, server/sessions/redirect.h)
// keeps its owner's address in the status's details, for RedirectToOwner.
grpc::Status ToGrpc(const absl::Status& s);

// RedirectToOwner: the interceptor that moves the address ToGrpc put in a status's details
// into the trailing metadata `oldex-owner: HOST:PORT` (net::kOwnerMetadata), so that every
// client reads it in one place.  Calls of the methods ReportsItself() names get no interceptor
// (neither this nor CallCounting): they do the same themselves with OwnerIntoTrailer().
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RedirectToOwner();

// NamesOwner: whether `status` sends the client to the session's owner (ToGrpc put the owner's
// address in its details): routing, not a refusal.
bool NamesOwner(const grpc::Status& status);

// OwnerIntoTrailer is what RedirectToOwner does to the status a call ends with, for a call it
// does not see: the owner's address ToGrpc put in `status`'s details goes into `context`'s
// trailing metadata, and `status` is returned without it.  Call it before Finish.
grpc::Status OwnerIntoTrailer(const grpc::Status& status, grpc::ServerContextBase& context);

// The streams the server's QueuedStream serves (queued_stream.h).
inline constexpr char kStreamTrainMethod[] = "/oldex.v1.Learner/StreamTrain";
inline constexpr char kRobotLinkMethod[] = "/oldex.v1.RobotLink/Connect";

// ReportsItself: whether calls of `method` ("/oldex.v1.Learner/StreamTrain") count themselves
// and move a redirect's owner into their trailer at their end, and so get no server
// interceptor.  With any interceptor on a call, gRPC (1.51) takes each of its operations
// through the core twice (CallOpSet::FinalizeResult runs the interceptors, then
// ContinueFinalizeResultAfterInterception starts an empty batch for the real completion): one
// more completion per message read or written, which is a stream's every message.  Measured
// in docs/server.md ("Figures").  True for the QueuedStream methods above.
bool ReportsItself(std::string_view method);

// NotReady answers calls that arrive while the server is still loading its sessions.
inline absl::Status NotReadyStatus() {
  return absl::UnavailableError("the server is starting; retry shortly");
}
inline grpc::Status NotReady() { return ToGrpc(NotReadyStatus()); }

}  // namespace oldex::server
