#include "server/sessions/redirect.h"

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "common/net/call.h"

namespace oldex::server {
namespace {

constexpr char kPayloadUrl[] = "type.oldex.dev/owner";

}  // namespace

absl::Status OwnedElsewhere(const std::string& session, const std::string& address) {
  absl::Status s = absl::FailedPreconditionError(
      absl::StrCat("session '", session, "' is served by the oldex-server at ", address,
                   " (trailing metadata ", net::kOwnerMetadata, "); send its calls there"));
  s.SetPayload(kPayloadUrl, absl::Cord(address));
  return s;
}

std::optional<std::string> OwnerOf(const absl::Status& status) {
  auto p = status.GetPayload(kPayloadUrl);
  if (!p) return std::nullopt;
  return std::string(*p);
}

}  // namespace oldex::server
