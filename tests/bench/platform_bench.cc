// What the machine charges for the steps every request to oldex-server takes, whatever the
// server's own code does: the floor under its per-message costs and its latency tail.
//   BM_Syscall             one system call (getppid)
//   BM_ThreadHandoff       a round trip between two threads through a mutex and condition
//                          variable: two hand-offs, as between gRPC's threads and the pool's
//   BM_LoopbackRoundTrip   one byte there and back over loopback TCP between two threads: the
//                          least any RPC's transport pays
//   BM_WriteAndSync        4 KiB appended to a file and fdatasync'd: the least a durable
//                          commit pays
// Run: build/tests/bench/platform_bench  (figures and what they explain: docs/server.md).
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

namespace {

void BM_Syscall(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(syscall(SYS_getppid));
}
BENCHMARK(BM_Syscall);

void BM_ThreadHandoff(benchmark::State& state) {
  std::mutex mu;
  std::condition_variable cv;
  int turn = 0;  // 1: the echo thread's turn; 2: stop
  std::thread echo([&] {
    std::unique_lock lock(mu);
    for (;;) {
      cv.wait(lock, [&] { return turn != 0; });
      if (turn == 2) return;
      turn = 0;
      cv.notify_all();
    }
  });
  for (auto _ : state) {
    std::unique_lock lock(mu);
    turn = 1;
    cv.notify_all();
    cv.wait(lock, [&] { return turn == 0; });
  }
  {
    std::lock_guard lock(mu);
    turn = 2;
  }
  cv.notify_all();
  echo.join();
}
BENCHMARK(BM_ThreadHandoff)->UseRealTime();

void BM_LoopbackRoundTrip(benchmark::State& state) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  if (listener < 0 || bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      listen(listener, 1) != 0 ||
      getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    state.SkipWithError("cannot listen on loopback");
    return;
  }
  std::thread echo([listener] {
    const int s = accept(listener, nullptr, nullptr);
    char c;
    while (s >= 0 && read(s, &c, 1) == 1 && write(s, &c, 1) == 1) {
    }
    if (s >= 0) close(s);
  });
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (connect(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    state.SkipWithError("cannot connect on loopback");
  } else {
    char c = 'x';
    for (auto _ : state) {
      if (write(s, &c, 1) != 1 || read(s, &c, 1) != 1) {
        state.SkipWithError("the round trip failed");
        break;
      }
    }
  }
  close(s);  // the echo thread reads EOF and ends
  echo.join();
  close(listener);
}
BENCHMARK(BM_LoopbackRoundTrip)->UseRealTime();

void BM_WriteAndSync(benchmark::State& state) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("oldex_platform_bench_" + std::to_string(getpid()));
  const int fd = open(path.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0600);
  if (fd < 0) {
    state.SkipWithError("cannot create a file in the temporary directory");
    return;
  }
  const std::string page(4096, 'x');
  for (auto _ : state) {
    if (write(fd, page.data(), page.size()) != static_cast<ssize_t>(page.size()) ||
        fdatasync(fd) != 0) {
      state.SkipWithError("write or fdatasync failed");
      break;
    }
  }
  close(fd);
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteAndSync)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
