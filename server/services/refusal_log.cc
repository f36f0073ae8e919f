#include "server/services/refusal_log.h"

#include <string>

#include "common/net/call.h"
#include "server/services/grpc_status.h"
#include "spdlog/spdlog.h"

namespace oldex::server {

void RefusalLog::Refused(std::string_view method, std::string_view peer,
                         const grpc::Status& status) {
  const grpc::StatusCode code = status.error_code();
  if (code == grpc::StatusCode::OK || code == grpc::StatusCode::CANCELLED || NamesOwner(status)) {
    return;
  }
  const Clock::time_point now = now_();
  std::uint64_t held = 0;
  {
    std::lock_guard lock(mu_);
    std::pair<std::string, int> key(method, static_cast<int>(code));
    if (kinds_.size() >= kMaxKinds && !kinds_.contains(key)) {
      key.first.clear();  // the shared kind of this code
    }
    const auto [it, first] = kinds_.try_emplace(std::move(key));
    Kind& k = it->second;
    if (!first && now - k.last_line < every_) {
      ++k.held;
      return;
    }
    held = k.held;
    k = {now, 0};
  }
  const std::string more =
      held == 0 ? std::string() : "; " + std::to_string(held) + " more like it held back";
  spdlog::warn("{} from {} refused: {}: {}{}", method, peer, net::CodeName(code),
               status.error_message(), more);
}

}  // namespace oldex::server
