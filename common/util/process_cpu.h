// process_cpu.h — how much CPU a process (from /proc) or the calling thread has used (Linux).
//
//   const std::optional<double> before = util::CpuSeconds(server_pid);
//   ...
//   const double used = *util::CpuSeconds(server_pid) - *before;   // seconds of CPU
#pragma once

#include <time.h>
#include <unistd.h>

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace oldex::util {

// CpuSeconds: the user and system CPU time process `pid` has used (/proc/PID/stat, fields 14
// and 15); nullopt when it cannot be read (no such process, no /proc).
inline std::optional<double> CpuSeconds(int pid) {
  if (pid <= 0) return std::nullopt;
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return std::nullopt;
  // The command name (field 2) is in parentheses and may hold spaces: count after its end.
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos || close + 2 > stat.size()) return std::nullopt;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int n = 3; n <= 15 && fields >> field; ++n) {
    if (n == 14) utime = std::stoull(field);
    if (n == 15) stime = std::stoull(field);
  }
  const long ticks = sysconf(_SC_CLK_TCK);
  if (ticks <= 0) return std::nullopt;
  return static_cast<double>(utime + stime) / static_cast<double>(ticks);
}

// ThreadCpuSeconds: the CPU time the calling thread has used (CLOCK_THREAD_CPUTIME_ID, to the
// nanosecond; a system call, 1-2 µs on the project's VM).  The difference of two readings is the
// thread's work between them without the time it waited for a core or a lock.
inline double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

}  // namespace oldex::util
