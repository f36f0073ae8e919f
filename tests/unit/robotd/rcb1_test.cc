// The RCB-1 protocol against the test vectors of docs/rcb1.md §1.4, byte for byte, and the driver
// against the board emulator over a real pseudo-terminal, with dropped and corrupted replies.
#include <gtest/gtest.h>

#include "robotd/serial/rcb1_driver.h"
#include "robotd/serial/rcb1_emulator.h"
#include "tests/testing/wait.h"

namespace oldex::robotd::rcb1 {
namespace {

Packet Bytes(std::initializer_list<int> v) {
  Packet p;
  for (int x : v) p.push_back(static_cast<std::uint8_t>(x));
  return p;
}

const Positions kBoard0Home = {0x05, 0x00, 0x5A, 0x00, 0x00, 0x5A,
                               0xAF, 0xB4, 0x5A, 0x00, 0x00, 0x00};
const Positions kBoard1Home = {0x58, 0x73, 0x73, 0x5A, 0x5C, 0x00,
                               0x5C, 0x41, 0x41, 0x5A, 0x58, 0x00};

// docs/rcb1.md §1.4.
TEST(Rcb1Protocol, BuildsTheReferenceTestVectors) {
  EXPECT_EQ(GetBoardId(), Bytes({0xFE, 0x7E}));
  Positions all45;
  all45.fill(0x2D);
  Packet expect(16, 0x2D);  // FD 00 03 2D×12 1C
  expect[0] = 0xFD;
  expect[1] = 0x00;
  expect[2] = 0x03;
  expect[15] = 0x1C;
  EXPECT_EQ(*SetPositions(0, 3, all45), expect);
  EXPECT_EQ(*GetPositions(1), Bytes({0xFC, 0x01, 0x7D}));
  EXPECT_EQ(*PlayMotion(0, 1), Bytes({0xEF, 0x00, 0x01, 0x70}));
  // Found by an audit: board 256 went out as board 0 (the id cut to a byte), so `servo
  // --board 256 home` stored board 0's home.  Every request checks the id.
  for (int board : {-1, 32, 256}) {
    EXPECT_EQ(GetPositions(board).status().code(), absl::StatusCode::kInvalidArgument) << board;
    EXPECT_EQ(SetHome(board).status().code(), absl::StatusCode::kInvalidArgument) << board;
    EXPECT_EQ(GetHome(board).status().code(), absl::StatusCode::kInvalidArgument) << board;
    EXPECT_EQ(PlayMotion(board, 0).status().code(), absl::StatusCode::kInvalidArgument) << board;
  }
  EXPECT_EQ(PlayMotion(0, 40).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(*SetPositions(0, 4, kBoard0Home),
            Bytes({0xFD, 0x00, 0x04, 0x05, 0x00, 0x5A, 0x00, 0x00, 0x5A, 0xAF, 0xB4, 0x5A, 0x00,
                   0x00, 0x00, 0x77}));
  EXPECT_EQ(*SetPositions(1, 4, kBoard1Home),
            Bytes({0xFD, 0x01, 0x04, 0x58, 0x73, 0x73, 0x5A, 0x5C, 0x00, 0x5C, 0x41, 0x41, 0x5A,
                   0x58, 0x00, 0x06}));                  // the checksum equals ACK
  EXPECT_EQ(Checksum(Bytes({0xFF, 0x5A, 0x02})), 0x5B);  // the doc's worked example
  const auto reply =
      Bytes({0x01, 0x58, 0x73, 0x73, 0x5A, 0x5C, 0x00, 0x5C, 0x41, 0x41, 0x5A, 0x58, 0x00, 0x05});
  EXPECT_EQ(*ParsePositions(reply, 1), kBoard1Home);
}

TEST(Rcb1Protocol, RejectsBadArgumentsAndBadReplies) {
  Positions p;
  p.fill(90);
  EXPECT_EQ(SetPositions(32, 0, p).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SetPositions(0, 8, p).status().code(), absl::StatusCode::kInvalidArgument);
  p[4] = 181;
  EXPECT_NE(SetPositions(0, 0, p).status().message().find("channel 5"), std::string::npos);
  EXPECT_EQ(CheckAck(Bytes({0x01, 0x06}), 0).code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(CheckAck(Bytes({0x00, 0x15}), 0).code(), absl::StatusCode::kDataLoss);
  auto bad =
      Bytes({0x01, 0x58, 0x73, 0x73, 0x5A, 0x5C, 0x00, 0x5C, 0x41, 0x41, 0x5A, 0x58, 0x00, 0x06});
  EXPECT_NE(ParsePositions(bad, 1).status().message().find("checksum"), std::string::npos);
}

TEST(Rcb1Emulator, AnswersTheTableAndResynchronises) {
  double now = 0;
  Rcb1Emulator boards({0, 1}, [&] { return now; });
  auto feed = [&](const Packet& p) {
    std::optional<Packet> reply;
    for (std::uint8_t b : p) {
      if (auto r = boards.Feed(b)) reply = r;
    }
    return reply;
  };
  // Garbage first: skipped until a command byte.
  EXPECT_FALSE(feed(Bytes({0x00, 0x12, 0x5A})).has_value());
  EXPECT_EQ(*feed(*SetPositions(1, 4, kBoard1Home)), Bytes({0x01, 0x06}));
  now = 10;  // long enough for any move
  EXPECT_EQ(*feed(*GetPositions(1)), Bytes({0x01, 0x58, 0x73, 0x73, 0x5A, 0x5C, 0x00, 0x5C, 0x41,
                                            0x41, 0x5A, 0x58, 0x00, 0x05}));
  // A bad checksum, or a board not on the line, gets no reply.
  Packet bad = *GetPositions(0);
  bad.back() ^= 1;
  EXPECT_EQ(*feed(bad), Packet{});
  EXPECT_EQ(*feed(*GetPositions(5)), Packet{});
  // Moves take time at a speed: 90 -> 0 at speed 7 takes 90 × 0.0178 s.
  Positions zero{};
  ASSERT_EQ(*feed(*SetPositions(0, 7, zero)), Bytes({0x00, 0x06}));
  now += 0.5 * 90 * SecondsPerDegree(7);
  EXPECT_NEAR(boards.Current(0)[0], 45, 1);
  now += 10;
  EXPECT_EQ(boards.Current(0)[0], 0);
}

class Rcb1OverPty : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(pty_.ok()) << "no pseudo-terminal";
    auto port = SerialPort::Open(pty_.path(), {});
    ASSERT_TRUE(port.ok()) << port.status();
    // Generous slack: a loaded CI machine must not turn a slow reply into a retry.
    driver_ = std::make_unique<Rcb1Driver>(
        *std::move(port), DriverOptions{.tries = 4, .slack = std::chrono::milliseconds(200)});
  }
  PtyRcb1 pty_{{0, 1}};
  std::unique_ptr<Rcb1Driver> driver_;
};

TEST_F(Rcb1OverPty, SetsReadsAndHomesBothBoards) {
  ASSERT_TRUE(driver_->SetPositions(0, 0, kBoard0Home).ok());
  ASSERT_TRUE(driver_->SetPositions(1, 0, kBoard1Home).ok());
  // The servos move at their speed (180° at speed 0 ≈ 0.5 s): poll until they are there.
  absl::StatusOr<Positions> p;
  EXPECT_TRUE(oldex::testing::WaitUntil(
      [&] {
        p = driver_->GetPositions(1);
        return p.ok() && *p == kBoard1Home;
      },
      std::chrono::seconds(10), std::chrono::milliseconds(20)))
      << "board 1 never reached its home positions: "
      << (p.ok() ? "it stayed elsewhere" : p.status().ToString());
  ASSERT_TRUE(driver_->SetHome(0).ok());
  auto home = driver_->GetHome(0);
  ASSERT_TRUE(home.ok());
  EXPECT_EQ(*home, kBoard0Home);
  EXPECT_EQ(driver_->retries(), 0u);
}

TEST_F(Rcb1OverPty, StoresAndPlaysAMotionOnEveryBoard) {
  Positions up;
  up.fill(120);
  for (int b : {0, 1}) {
    ASSERT_TRUE(driver_->WriteMotionPosition(b, 3, 0, 0, up).ok());
    ASSERT_TRUE(driver_->SetMotionCount(b, 3, 1).ok());
  }
  EXPECT_EQ(pty_.motion_count(1, 3), 1);
  ASSERT_TRUE(driver_->PlayMotion({0, 1}, 3).ok());
  EXPECT_TRUE(oldex::testing::WaitUntil(
      [&] { return pty_.Current(0)[5] == 120 && pty_.Current(1)[11] == 120; },
      std::chrono::seconds(10), std::chrono::milliseconds(20)))
      << "the motion never reached 120: " << int{pty_.Current(0)[5]} << ", "
      << int{pty_.Current(1)[11]};
  EXPECT_EQ(driver_->PlayMotion({0}, 40).code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(Rcb1OverPty, RetriesADroppedReplyAndABadChecksum) {
  pty_.DropReplies(1);
  auto p = driver_->GetPositions(0);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(driver_->retries(), 1u);
  pty_.CorruptReplies(1);
  p = driver_->GetPositions(0);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(driver_->retries(), 2u);
  pty_.CorruptReplies(1);  // an ACK that is not one
  EXPECT_TRUE(driver_->SetHome(1).ok());
  EXPECT_EQ(driver_->retries(), 3u);
}

TEST_F(Rcb1OverPty, GivesUpAfterItsTriesWithAClearError) {
  pty_.DropReplies(4);
  const absl::Status s = driver_->SetHome(0);
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(s.message().find("failed 4 tries"), std::string::npos) << s;
  EXPECT_TRUE(driver_->SetHome(0).ok());  // and the line still works
}

TEST(SerialPort, MissingDeviceIsUnavailable) {
  auto port = SerialPort::Open("/dev/oldex-no-such-tty", {});
  EXPECT_EQ(port.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(port.status().message().find("/dev/oldex-no-such-tty"), std::string::npos);
}

}  // namespace
}  // namespace oldex::robotd::rcb1
