// Ingest threads lower their own priority (server/sessions/thread_priority.h), once, and no other
// thread's; a nice value of 0 leaves every thread alone.
#include "server/sessions/thread_priority.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <thread>

namespace oldex::server {
namespace {

int OwnNice() { return getpriority(PRIO_PROCESS, static_cast<id_t>(gettid())); }

int NiceAfterLowering() {
  int nice = -100;
  std::thread([&] {
    LowerForIngest();
    LowerForIngest();  // once per thread: a second call changes nothing
    nice = OwnNice();
  }).join();
  return nice;
}

TEST(ThreadPriority, OnlyTheIngestThreadIsLowered) {
  const int before = OwnNice();
  SetIngestNice(0);
  EXPECT_EQ(NiceAfterLowering(), before);
  SetIngestNice(7);
  // Raising the nice value is always allowed; lowering it (when the test itself runs niced
  // above 7) only for root.
  EXPECT_EQ(NiceAfterLowering(), before <= 7 || geteuid() == 0 ? 7 : before);
  EXPECT_EQ(OwnNice(), before);  // this thread never asked
  SetIngestNice(0);
}

}  // namespace
}  // namespace oldex::server
