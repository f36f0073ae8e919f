#include "server/sessions/thread_priority.h"

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "spdlog/spdlog.h"

namespace oldex::server {
namespace {

std::atomic<int> ingest_nice{0};

}  // namespace

void SetIngestNice(int nice) { ingest_nice = nice; }

void LowerForIngest() {
  thread_local bool lowered = false;
  const int nice = ingest_nice.load();
  if (lowered || nice == 0) return;
  lowered = true;
  // Linux: PRIO_PROCESS with a thread id sets that thread's nice value alone.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) != 0) {
    static std::atomic<bool> warned{false};
    if (!warned.exchange(true)) {
      spdlog::warn("cannot give ingest threads nice {}: {}", nice, std::strerror(errno));
    }
  }
}

}  // namespace oldex::server
