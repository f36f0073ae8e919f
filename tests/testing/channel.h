// channel.h — the tests' gRPC channel to a server under test: plaintext, and every call on it
// (unary or stream) has a deadline even where the test sets none, so that a server that never
// answers fails the test with DEADLINE_EXCEEDED instead of hanging it until ctest's timeout.
//
//   auto channel = testing::TestChannel(server.address());
//   grpc::ClientContext ctx;  // no deadline set: kCallDeadlineSeconds applies
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

namespace oldex::testing {

// kCallDeadlineSeconds: longer than any call a test makes on purpose.  (gRPC counts a
// service-config timeout from a slightly earlier clock reading than the call's start, by up to
// a couple of seconds here, so it is not a precise deadline.)
inline constexpr int kCallDeadlineSeconds = 120;

// TestChannel: a plaintext channel to `address` with `args` and the default deadline (a service
// config whose method config matches every method; it replaces any service config in `args`);
// a call's own earlier deadline wins.
inline std::shared_ptr<grpc::Channel> TestChannel(const std::string& address,
                                                  grpc::ChannelArguments args = {}) {
  args.SetServiceConfigJSON(R"({"methodConfig": [{"name": [{}], "timeout": ")" +
                            std::to_string(kCallDeadlineSeconds) + R"(s"}]})");
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

// WithCallDeadline gives `ctx` the same deadline, for calls on channels made elsewhere (TLS
// channels from net::OpenChannel, say).
inline grpc::ClientContext& WithCallDeadline(grpc::ClientContext& ctx) {
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(kCallDeadlineSeconds));
  return ctx;
}

}  // namespace oldex::testing
