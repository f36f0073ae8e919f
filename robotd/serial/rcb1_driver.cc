#include "robotd/serial/rcb1_driver.h"

#include <thread>

#include "absl/strings/str_cat.h"

namespace oldex::robotd::rcb1 {

absl::StatusOr<Packet> Rcb1Driver::Transact(
    const Packet& request, const std::function<absl::Status(const Packet&)>& check) {
  const CommandInfo info = *Info(request.front());
  absl::Status last;
  for (int attempt = 0; attempt < options_.tries; ++attempt) {
    if (attempt > 0) {
      ++retries_;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      port_.FlushInput();
    }
    if (auto s = port_.Write(request); !s.ok()) return s;
    auto reply = port_.Read(static_cast<std::size_t>(info.reply_bytes),
                            std::chrono::milliseconds(info.reply_timeout_ms) + options_.slack);
    if (!reply.ok()) {
      last = reply.status();
      continue;
    }
    last = check(*reply);
    if (last.ok()) return reply;
  }
  return absl::UnavailableError(absl::StrCat("RCB-1 command ", absl::Hex(request.front()),
                                             " failed ", options_.tries,
                                             " tries; last: ", last.message()));
}

absl::Status Rcb1Driver::TransactAck(const absl::StatusOr<Packet>& request, int board) {
  if (!request.ok()) return request.status();
  return Transact(*request, [board](const Packet& r) { return CheckAck(r, board); }).status();
}

absl::Status Rcb1Driver::SetPositions(int board, int speed, const Positions& positions) {
  return TransactAck(rcb1::SetPositions(board, speed, positions), board);
}

absl::StatusOr<Positions> Rcb1Driver::ReadPositions(const absl::StatusOr<Packet>& request,
                                                    int board) {
  if (!request.ok()) return request.status();
  auto reply =
      Transact(*request, [board](const Packet& r) { return ParsePositions(r, board).status(); });
  if (!reply.ok()) return reply.status();
  return ParsePositions(*reply, board);
}

absl::StatusOr<Positions> Rcb1Driver::GetPositions(int board) {
  return ReadPositions(rcb1::GetPositions(board), board);
}

absl::Status Rcb1Driver::SetHome(int board) { return TransactAck(rcb1::SetHome(board), board); }

absl::StatusOr<Positions> Rcb1Driver::GetHome(int board) {
  return ReadPositions(rcb1::GetHome(board), board);
}

absl::Status Rcb1Driver::WriteMotionPosition(int board, int motion, int position, int speed,
                                             const Positions& positions) {
  return TransactAck(rcb1::WriteMotionPosition(board, motion, position, speed, positions), board);
}

absl::Status Rcb1Driver::SetMotionCount(int board, int motion, int count) {
  return TransactAck(rcb1::SetMotionCount(board, motion, count), board);
}

absl::Status Rcb1Driver::PlayMotion(const std::vector<int>& boards, int motion) {
  for (int b : boards) {
    if (auto s = TransactAck(rcb1::PlayMotion(b, motion), b); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace oldex::robotd::rcb1
