// Fuzz target: the RCB-1 reply parser (bytes from a serial line are untrusted).  Any reply is
// an ACK or not, and a position set or a DATA_LOSS status (a channel's byte may be one of the
// protocol's special values above 180, so positions are not range-checked here); a reply that
// parses is exactly 14 bytes from that board.
#include <cstdint>
#include <span>

#include "robotd/serial/rcb1_protocol.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int board = data[0] % 32;
  const std::span<const std::uint8_t> reply(data + 1, size - 1);
  const bool ack = oldex::robotd::rcb1::CheckAck(reply, board).ok();
  const bool positions = oldex::robotd::rcb1::ParsePositions(reply, board).ok();
  if (ack || positions) FuzzAccepted();
  if (positions) {
    FuzzRequire(reply.size() == 14 && reply[0] == board,
                "a reply that parses is 14 bytes from that board");
  }
  return 0;
}
