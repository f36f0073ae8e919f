// call.h — how every oldex client runs a call against a session: it names the session in
// metadata (for proxies that route by session, deploy/envoy) and follows a redirect to the
// server that serves it (several servers on one store, docs/server.md "Several servers").
//
// A server that does not serve a session answers FAILED_PRECONDITION with the serving server's
// address in trailing metadata `oldex-owner`; a client asks there once (a second redirect is
// the answer it returns).
#pragma once

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "absl/status/statusor.h"

namespace oldex::net {

inline constexpr char kOwnerMetadata[] = "oldex-owner";      // server -> client: HOST:PORT
inline constexpr char kSessionMetadata[] = "oldex-session";  // client -> proxies: the session

// CodeName: a gRPC status code as its name (NOT_FOUND), for people to read.
std::string CodeName(grpc::StatusCode code);

// RedirectIn: the server a finished call was sent to, if its answer (`status`, `context`'s
// trailing metadata) is a redirect.
std::optional<std::string> RedirectIn(const grpc::ClientContext& context,
                                      const grpc::Status& status);

// SessionOf: the value of a request's string field `session`, "" if it has none.
std::string SessionOf(const google::protobuf::Message& request);

// Opens a channel to the address a redirect names (with the caller's security).
using ChannelOpener =
    std::function<absl::StatusOr<std::shared_ptr<grpc::Channel>>(const std::string& target)>;

// A call's settings, for the first attempt and the redirected one alike (a token is the
// channel's: net::OpenChannel).
struct CallOptions {
  std::string session;  // named in metadata; "" = none
  std::optional<std::chrono::system_clock::time_point> deadline;
};

// FollowRedirect runs `attempt` (any call, unary or streaming, on the context it is given) on
// `stub`, and once more on the server a redirect names, on a channel from `open` (a channel
// that cannot be opened is the call's UNAVAILABLE answer, naming the server and why).  Each attempt
// gets a fresh context with the options' deadline and session metadata.
template <typename Stub>
grpc::Status FollowRedirect(
    const ChannelOpener& open, Stub& stub, const CallOptions& options,
    const std::function<grpc::Status(Stub&, grpc::ClientContext&)>& attempt) {
  auto run = [&](Stub& on) {
    grpc::ClientContext context;
    if (options.deadline) context.set_deadline(*options.deadline);
    if (!options.session.empty()) context.AddMetadata(kSessionMetadata, options.session);
    grpc::Status status = attempt(on, context);
    return std::pair(status, RedirectIn(context, status));
  };
  auto [status, owner] = run(stub);
  if (!owner) return status;
  const auto channel = open(*owner);
  if (!channel.ok()) {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        "redirected to " + *owner + ": " + std::string(channel.status().message()));
  }
  Stub there(*channel);
  return run(there).first;
}

// UnaryCall: FollowRedirect for one unary `method`, the request's session named in metadata.
template <typename Stub, typename Request, typename Response>
grpc::Status UnaryCall(const ChannelOpener& open, Stub& stub,
                       grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                    Response*),
                       const Request& request, Response* response,
                       std::chrono::system_clock::time_point deadline) {
  return FollowRedirect<Stub>(open, stub, {.session = SessionOf(request), .deadline = deadline},
                              [&](Stub& on, grpc::ClientContext& context) {
                                return (on.*method)(&context, request, response);
                              });
}

}  // namespace oldex::net
