#include "clients/web/svg.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"

extern char** environ;

namespace oldex::web {
namespace {

// A pipe whose ends close themselves.
struct Pipe {
  int fd[2] = {-1, -1};
  Pipe() {
    if (pipe2(fd, O_CLOEXEC) != 0) fd[0] = fd[1] = -1;
  }
  ~Pipe() { Close(0), Close(1); }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  void Close(int end) {
    if (fd[end] >= 0) close(fd[end]);
    fd[end] = -1;
  }
  bool ok() const { return fd[0] >= 0; }
};

}  // namespace

absl::StatusOr<std::string> DotToSvg(const std::string& dot, std::chrono::milliseconds timeout) {
  Pipe in, out, err;
  if (!in.ok() || !out.ok() || !err.ok()) {
    return absl::InternalError(absl::StrCat("cannot make a pipe for Graphviz: ", strerror(errno)));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in.fd[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out.fd[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err.fd[1], 2);
  // Nothing else of ours reaches `dot`: cpp-httplib's accepted sockets are not close-on-exec,
  // and a browser's connection held open by a child would outlive its request.
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  char arg0[] = "dot", arg1[] = "-Tsvg";
  char* argv[] = {arg0, arg1, nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, "dot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot run Graphviz 'dot' (", strerror(spawned), "); install graphviz"));
  }
  in.Close(0), out.Close(1), err.Close(1);
  fcntl(in.fd[1], F_SETFL, O_NONBLOCK);
  std::string svg, errors;
  std::size_t written = 0;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool timed_out = false;
  int poll_error = 0;
  while (out.fd[0] >= 0 || err.fd[0] >= 0) {
    std::array<pollfd, 3> fds{};
    nfds_t n = 0;
    if (in.fd[1] >= 0) fds[n++] = {in.fd[1], POLLOUT, 0};
    if (out.fd[0] >= 0) fds[n++] = {out.fd[0], POLLIN, 0};
    if (err.fd[0] >= 0) fds[n++] = {err.fd[0], POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    if (poll(fds.data(), n, static_cast<int>(left.count())) < 0 && errno != EINTR) {
      poll_error = errno;
      break;
    }
    for (nfds_t i = 0; i < n; ++i) {
      if (fds[i].revents == 0) continue;
      if (fds[i].fd == in.fd[1]) {
        const ssize_t w = write(in.fd[1], dot.data() + written, dot.size() - written);
        if (w > 0) written += static_cast<std::size_t>(w);
        if (w < 0 && errno != EAGAIN) written = dot.size();  // dot closed its input: read why
        if (written == dot.size()) in.Close(1);
        continue;
      }
      const bool is_out = fds[i].fd == out.fd[0];
      char buffer[1 << 14];
      const ssize_t r = read(fds[i].fd, buffer, sizeof buffer);
      if (r > 0) {
        (is_out ? svg : errors).append(buffer, static_cast<std::size_t>(r));
      } else if (r == 0 || errno != EINTR) {
        (is_out ? out : err).Close(0);
      }
    }
  }
  if (timed_out || poll_error) kill(pid, SIGKILL);  // then waitpid cannot wait for ever
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (poll_error) return absl::InternalError(absl::StrCat("poll: ", strerror(poll_error)));
  if (timed_out) {
    return absl::DeadlineExceededError(absl::StrCat("Graphviz 'dot' took more than ",
                                                    timeout.count(), " ms; the tree is too large"));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return absl::InternalError(absl::StrCat("Graphviz 'dot' failed: ", errors));
  }
  return svg;
}

}  // namespace oldex::web
