// server_process.h — real programs as child processes.  ChildProcess runs one and waits for
// its ready line on stdout; ServerProcess is oldex-server on 127.0.0.1 with port 0, its chosen
// port read back from its "listening on HOST:PORT" line.
//
//   ServerProcess server(OLDEX_SERVER, {"--data-dir", dir});
//   ASSERT_TRUE(server.started()) << server.log();
//   auto channel = TestChannel(server.address());   // tests/testing/channel.h
//   server.Kill(SIGKILL);  or  EXPECT_EQ(server.Stop(), 0);   // SIGTERM, exit status
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tests/testing/scratch_dir.h"

extern char** environ;

namespace oldex::testing {

// ChildProcess runs `argv` (argv[0] is the program's path) with stderr to a log file, and waits
// until it prints a stdout line starting with `ready`; the rest of that line is ready_line().
class ChildProcess {
 public:
  ChildProcess(std::vector<std::string> argv_s, std::string ready,
               std::chrono::seconds timeout = std::chrono::seconds(30))
      : ready_(std::move(ready)) {
    log_path_ =
        std::filesystem::temp_directory_path() /
        ("oldex_child_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++) + ".log");
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    int out[2];
    if (pipe(out) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_addclose(&fa, out[0]);
    posix_spawn_file_actions_addopen(&fa, 2, log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, argv_s.front().c_str(), &fa, nullptr, argv.data(), environ) != 0) {
      pid_ = -1;
    }
    posix_spawn_file_actions_destroy(&fa);
    close(out[1]);
    stdout_ = out[0];
    if (pid_ > 0) ReadReadyLine(timeout);
  }
  ~ChildProcess() {
    if (pid_ > 0) Kill(SIGKILL);
    if (stdout_ >= 0) close(stdout_);
    std::filesystem::remove(log_path_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return started_; }
  pid_t pid() const { return pid_; }
  const std::string& ready_line() const { return line_; }
  std::string log() const { return ReadFile(log_path_); }
  // LogLinesWith: how many lines of the log hold every one of `words`.
  int LogLinesWith(std::initializer_list<std::string_view> words) const {
    std::istringstream lines(log());
    int n = 0;
    for (std::string line; std::getline(lines, line);) {
      bool all = true;
      for (std::string_view w : words) all = all && line.find(w) != std::string::npos;
      n += all ? 1 : 0;
    }
    return n;
  }

  // Signal sends `sig` and does not wait.
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  // Kill sends `sig` and waits; returns the wait status.
  int Kill(int sig) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  // Stop sends SIGTERM and returns the exit code (-1 if it did not exit normally).
  int Stop() {
    const int status = Kill(SIGTERM);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  void ReadReadyLine(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::string line;
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{stdout_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char c;
      if (read(stdout_, &c, 1) != 1) return;  // the program exited
      if (c != '\n') {
        line += c;
        continue;
      }
      if (line.rfind(ready_, 0) == 0) {
        line_ = line.substr(ready_.size());
        started_ = true;
        return;
      }
      line.clear();
    }
  }

  std::string ready_;
  pid_t pid_ = -1;
  int stdout_ = -1;
  std::filesystem::path log_path_;
  std::string line_;
  bool started_ = false;
};

class ServerProcess : public ChildProcess {
 public:
  // Starts `binary --listen LISTEN --log-level debug args...`; port 0 picks a free port (a
  // restart passes the address it had, so that clients find it again).
  ServerProcess(const std::string& binary, std::vector<std::string> args,
                std::chrono::seconds timeout = std::chrono::seconds(30),
                const std::string& listen = "127.0.0.1:0")
      : ChildProcess(Argv(binary, listen, std::move(args)), "listening on ", timeout) {}
  const std::string& address() const { return ready_line(); }

 private:
  static std::vector<std::string> Argv(const std::string& binary, const std::string& listen,
                                       std::vector<std::string> args) {
    std::vector<std::string> v = {binary, "--listen", listen, "--log-level", "debug"};
    v.insert(v.end(), args.begin(), args.end());
    return v;
  }
};

}  // namespace oldex::testing
