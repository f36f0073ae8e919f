// oldex-robotd — the robot daemon (`run`) and the offline tools that check each stage on
// recorded data or a robot on the bench (detect, render, emulate-rcb1, servo).
// `oldex-robotd --help` lists the subcommands.
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "CLI/CLI.hpp"
#include "common/util/cli_checks.h"
#include "common/util/exit_codes.h"
#include "common/util/stop_signals.h"
#include "common/util/version.h"
#include "robotd/daemon.h"
#include "robotd/offline_commands.h"

namespace {

void AddRun(CLI::App& app, int& exit_code) {
  struct Args {
    std::string config, server, robot_id, session, camera, serial, log_level = "info";
    std::string tls_ca, tls_cert, tls_key, token_file;
    bool virtual_body = false, check_config = false;
    double time_scale = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Run the daemon: connect to oldex-server (RobotLink), perform the motions it sends "
      "through the RCB-1 boards, observe teachers through the camera and send the joint "
      "sequences up; reconnects by itself.  Stops on SIGINT/SIGTERM.  Settings come from "
      "--config (deploy/robotd/robot.yaml documents them); flags win.");
  cmd->footer(std::string(oldex::util::kExitCodesHelp) +
              "\noldex-robotd run retries a server it cannot reach until stopped; it exits 1 when "
              "the server refuses the robot for good (no such session, a bad robot id or token, "
              "for 10 s), 3 when its serial line or camera cannot be opened.");
  cmd->add_option("--config", a->config, "robot.yaml")->check(CLI::ExistingFile);
  cmd->add_option("--server", a->server,
                  "oldex-server address (default $OLDEX_SERVER, else 127.0.0.1:50051)");
  cmd->add_option("--robot-id", a->robot_id, "this robot's id, [A-Za-z0-9_.-]{1,64}");
  cmd->add_option("--session", a->session, "the session its observations train");
  cmd->add_option("--camera", a->camera,
                  "frame source: V4L2 index (0) or device (/dev/video0), firewire:N, a video "
                  "file, or an image pattern (frames/%04d.png)");
  cmd->add_option("--serial", a->serial, "RCB-1 serial device, e.g. /dev/ttyUSB0");
  cmd->add_flag("--virtual", a->virtual_body,
                "a virtual body: RCB-1 emulator on a pty (unless --serial), virtual camera");
  cmd->add_option("--time-scale", a->time_scale,
                  "virtual bodies: run this many times faster than real time")
      ->check(oldex::util::NumberIn(0.001, 1000));
  cmd->add_option("--tls-ca", a->tls_ca, "PEM CA of the server's certificate: connect with TLS");
  cmd->add_option("--tls-cert", a->tls_cert, "PEM client certificate (mutual TLS)");
  cmd->add_option("--tls-key", a->tls_key, "PEM private key of --tls-cert");
  cmd->add_option("--token-file", a->token_file,
                  "file holding this robot's token (default $OLDEX_TOKEN; docs/security.md)");
  cmd->add_flag("--check-config", a->check_config,
                "check the settings (file and flags) and exit: 0 if they are valid");
  cmd->add_option("--log-level", a->log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  cmd->callback([a, &exit_code] {
    spdlog::set_level(spdlog::level::from_str(a->log_level));
    // Settings by precedence: flags, then the file, then $OLDEX_SERVER, then the defaults.
    oldex::robotd::DaemonConfig c;
    if (const char* env = std::getenv("OLDEX_SERVER"); env && *env) c.server = env;
    if (!a->config.empty()) {
      auto loaded = oldex::robotd::LoadDaemonConfig(a->config, std::move(c));
      if (!loaded.ok()) {
        std::fprintf(stderr, "oldex-robotd: %s\n", std::string(loaded.status().message()).c_str());
        exit_code = oldex::util::kExitUsage;
        return;
      }
      c = *std::move(loaded);
    }
    if (!a->server.empty()) c.server = a->server;
    if (!a->robot_id.empty()) c.robot_id = a->robot_id;
    if (!a->session.empty()) c.session = a->session;
    if (!a->camera.empty()) c.camera = a->camera;
    if (!a->serial.empty()) c.serial = a->serial;
    if (a->virtual_body) c.virtual_body = true;
    if (a->time_scale > 0) c.time_scale = a->time_scale;
    if (!a->tls_ca.empty()) c.security.ca_file = a->tls_ca;
    if (!a->tls_cert.empty()) c.security.cert_file = a->tls_cert;
    if (!a->tls_key.empty()) c.security.key_file = a->tls_key;
    if (!a->token_file.empty()) c.token_file = a->token_file;
    if (auto s = oldex::robotd::CheckDaemonConfig(c); !s.ok()) {
      std::fprintf(stderr, "oldex-robotd run: %s\n", std::string(s.message()).c_str());
      exit_code = oldex::util::kExitUsage;
      return;
    }
    if (a->check_config) {
      std::printf("settings valid: robot %s, session %s, server %s, %s body, %zu joints\n",
                  c.robot_id.c_str(), c.session.c_str(), c.server.c_str(),
                  c.virtual_body ? "virtual" : "real", c.joints.joints().size());
      return;
    }
    // RunDaemon waits for SIGINT/SIGTERM; they are blocked before its threads start.
    oldex::util::BlockStopSignals();
    exit_code = oldex::robotd::RunDaemon(c);
  });
}

}  // namespace

int main(int argc, char** argv) {
  // Logs go to stderr: stdout carries the subcommands' results (JSON lines, ready lines).
  spdlog::set_default_logger(spdlog::stderr_color_mt("oldex-robotd"));

  CLI::App app{
      "oldex-robotd: the robot side of oldex — sticker landmarks from camera frames, joint "
      "angles, KHR-1 servos over RCB-1, the virtual robot, and the daemon that links a robot "
      "to oldex-server."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("oldex-robotd ") + oldex::util::kVersion);
  app.footer(oldex::util::kExitCodesHelp);
  int exit_code = 0;
  AddRun(app, exit_code);
  oldex::robotd::AddOfflineCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? oldex::util::kExitDone : oldex::util::kExitUsage;
  }
  return exit_code;
}
