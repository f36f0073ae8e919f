// The server address every client takes (--server, OLDEX_SERVER): a port gRPC would wrap or
// a target it could never reach is refused before any call, naming what is wrong.
#include "common/net/channel.h"

#include <gtest/gtest.h>

namespace oldex::net {
namespace {

TEST(CheckTarget, AcceptsHostPortSchemesAndUnixSockets) {
  for (const char* ok : {"127.0.0.1:50051", "localhost:1", "oldex.lab:65535", "[::1]:50051",
                         "dns:///oldex.lab:443", "unix:/run/oldex.sock", "oldex.lab", "[::1]"}) {
    EXPECT_TRUE(CheckTarget(ok).ok()) << ok << ": " << CheckTarget(ok);
  }
}

TEST(CheckTarget, RefusesPortsGrpcWouldWrapOrCannotUse) {
  EXPECT_EQ(CheckTarget("127.0.0.1:99999").message(),
            "server address '127.0.0.1:99999': the port '99999' is not a number from 1 to 65535");
  for (const char* bad : {"127.0.0.1:0", "127.0.0.1:", "127.0.0.1:50o51", "host:-1",
                          "dns:///h:70000", "[::1]:123456"}) {
    EXPECT_EQ(CheckTarget(bad).code(), absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_EQ(CheckTarget("").code(), absl::StatusCode::kInvalidArgument);
}

TEST(CheckTarget, OpenChannelRefusesABadTargetBeforeAnyCall) {
  const auto channel = OpenChannel("127.0.0.1:99999", {});
  EXPECT_EQ(channel.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace oldex::net
