// postgres_cluster.h — a real PostgreSQL server for tests: initdb in a temporary directory,
// postgres on a free loopback port, one fresh database per test.
//
//   PostgresCluster& pg = PostgresCluster::Shared();   // started once per test program
//   ASSERT_TRUE(pg.ok()) << pg.error();
//   std::string conninfo = pg.CreateDatabase("store_test_1");
//
// Debian's server binaries (/usr/lib/postgresql/<version>/bin) are used; CI installs the
// `postgresql` package.  initdb refuses to run as root, so as root both programs run as the
// `postgres` user the package creates.  The server is stopped ("immediate") and its directory
// removed when the program exits.
#pragma once

#include <fcntl.h>
#include <libpq-fe.h>
#include <pwd.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/testing/free_port.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::testing {

class PostgresCluster {
 public:
  static PostgresCluster& Shared() {
    static PostgresCluster cluster;
    return cluster;
  }

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  std::string conninfo(const std::string& db) const {
    return "host=127.0.0.1 port=" + std::to_string(port_) + " user=postgres dbname=" + db +
           " connect_timeout=5";
  }

  std::string uri(const std::string& db) const {
    return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/" + db;
  }

  // CreateDatabase makes an empty database (dropped first if it exists) and returns how to
  // connect to it.
  std::string CreateDatabase(const std::string& name) {
    PGconn* c = PQconnectdb(conninfo("postgres").c_str());
    PQclear(PQexec(c, "SET client_min_messages = warning"));
    PQclear(PQexec(c, ("DROP DATABASE IF EXISTS " + name).c_str()));
    PGresult* r = PQexec(c, ("CREATE DATABASE " + name).c_str());
    const bool created = PQresultStatus(r) == PGRES_COMMAND_OK;
    if (!created) ADD_FAILURE() << "CREATE DATABASE " << name << ": " << PQerrorMessage(c);
    PQclear(r);
    PQfinish(c);
    return conninfo(name);
  }

  ~PostgresCluster() {
    if (pid_ > 0) {
      ::kill(pid_, SIGQUIT);  // immediate shutdown
      int status;
      waitpid(pid_, &status, 0);
    }
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

 private:
  PostgresCluster() {
    const std::string bin = ServerBin();
    if (bin.empty()) {
      error_ = "no PostgreSQL server under /usr/lib/postgresql (apt-get install postgresql)";
      return;
    }
    dir_ = std::filesystem::temp_directory_path() / ("oldex_pg_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "data");
    if (geteuid() == 0) {
      const passwd* pw = getpwnam("postgres");
      if (!pw) {
        error_ = "running as root and there is no 'postgres' user to run PostgreSQL as";
        return;
      }
      uid_ = pw->pw_uid;
      gid_ = pw->pw_gid;
      for (const auto& p : {dir_, dir_ / "data"}) {
        if (chown(p.c_str(), uid_, gid_) != 0) error_ = "cannot chown " + p.string();
      }
      if (!error_.empty()) return;
    }
    const std::string log = (dir_ / "initdb.log").string();
    if (Run({bin + "/initdb", "-D", (dir_ / "data").string(), "-U", "postgres", "--auth=trust",
             "--no-sync", "-E", "UTF8"},
            log, /*wait=*/true) != 0) {
      error_ = "initdb failed: " + ReadFile(log);
      return;
    }
    port_ = FreePort();
    pid_ =
        Run({bin + "/postgres", "-D", (dir_ / "data").string(), "-p", std::to_string(port_), "-k",
             dir_.string(), "-c", "listen_addresses=127.0.0.1", "-c", "max_connections=50"},
            (dir_ / "postgres.log").string(), /*wait=*/false);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (PQping(conninfo("postgres").c_str()) != PQPING_OK) {
      if (std::chrono::steady_clock::now() > deadline) {
        error_ = "postgres did not start: " + ReadFile(dir_ / "postgres.log");
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  static std::string ServerBin() {
    std::string best;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/usr/lib/postgresql", ec)) {
      const auto bin = e.path() / "bin";
      if (std::filesystem::exists(bin / "postgres") && bin.string() > best) best = bin.string();
    }
    return best;
  }

  // Run starts argv (as the postgres user when root) with output to `log`; with `wait`, returns
  // its exit status, otherwise its pid.
  int Run(std::vector<std::string> argv, const std::string& log, bool wait) const {
    const pid_t pid = fork();
    if (pid == 0) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      if (uid_ != 0 && (setgid(gid_) != 0 || setuid(uid_) != 0)) _exit(127);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    if (!wait) return pid;
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  }

  std::filesystem::path dir_;
  uid_t uid_ = 0;
  gid_t gid_ = 0;
  int port_ = 0;
  pid_t pid_ = -1;
  std::string error_;
};

}  // namespace oldex::testing
