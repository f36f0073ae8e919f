// run_command.h — run a shell command as a user would and take its standard output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace oldex::testing {

struct CommandResult {
  int exit_code = -1;  // -1 when the command did not exit normally
  std::string out;
};

// RunCommand runs `command` with /bin/sh (redirections allowed) and waits for it.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace oldex::testing
