#include "robotd/daemon.h"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/api/sequence_proto.h"
#include "common/behavior/servo_error.h"
#include "common/util/exit_codes.h"
#include "common/util/names.h"
#include "common/util/stop_signals.h"
#include "common/util/version.h"
#include "robotd/body/body.h"
#include "robotd/camera/frame_source.h"
#include "robotd/link/link_client.h"
#include "robotd/motion/sequencer.h"

namespace oldex::robotd {
namespace {

const std::string kVersion = std::string("oldex-robotd ") + util::kVersion;

class Daemon {
 public:
  explicit Daemon(DaemonConfig config)
      : config_(std::move(config)),
        detector_(PaperLandmarks(config_.render.width, config_.render.height)),
        rng_(config_.servo_error.seed) {}

  absl::Status Init();
  v1::CommandDone Handle(const v1::ServerCommand& command);
  LinkClient& link() { return *link_; }
  Body& body() { return *body_; }
  // WatchLine checks the serial line every second until `stop`; losing it and getting it back
  // are logged and reported to the server as the robot's status.
  void WatchLine(const std::function<bool(std::chrono::milliseconds)>& stopped);

 private:
  double ServoError(int board, int channel_index, double target);
  absl::StatusOr<v1::JointSequence> Perform(const v1::PerformCommand& c);
  absl::StatusOr<std::uint64_t> Observe(const v1::ObserveCommand& c);
  v1::RobotStatus Status(const std::string& state) const;

  const DaemonConfig config_;
  LandmarkDetector detector_;
  std::mutex rng_mu_;
  std::mt19937_64 rng_;
  std::unique_ptr<Body> body_;
  std::unique_ptr<FrameSource> camera_;
  std::unique_ptr<LinkClient> link_;
  std::set<std::string> lost_;  // worker thread only
  std::mutex state_mu_;
  std::string state_ = "ready";  // what the robot reports while its line works
};

void Daemon::WatchLine(const std::function<bool(std::chrono::milliseconds)>& stopped) {
  bool up = true;
  while (!stopped(std::chrono::seconds(1))) {
    const absl::Status line = body_->CheckLine();
    if (line.ok() == up) continue;
    up = line.ok();
    std::string state;
    {
      std::lock_guard lock(state_mu_);
      state = up ? state_ : std::string(line.message());
    }
    link_->SetStatus(Status(state));
  }
}

double Daemon::ServoError(int board, int channel_index, double target) {
  for (const JointChannel& j : config_.joints.joints()) {
    if (j.board != board || j.channel != channel_index + 1) continue;
    const ServoErrorOptions& e = config_.servo_error;
    const double delta = behavior::TableOneDelta(j.joint, j.FromServo(target));
    auto it = e.sign.find(j.joint);
    const double sign = it == e.sign.end() ? 1 : it->second;
    std::uniform_real_distribution<double> u(-1, 1);
    std::lock_guard lock(rng_mu_);
    return j.sign * delta * (sign * e.scale + u(rng_) * e.noise);
  }
  return 0;
}

absl::Status Daemon::Init() {
  BodyOptions body{.serial = config_.serial,
                   .dtr_low = config_.dtr_low,
                   .joints = config_.joints,
                   .time_scale = config_.time_scale};
  if (config_.virtual_body && config_.serial.empty()) {
    body.servo_error = [this](int board, int channel, double target) {
      return ServoError(board, channel, target);
    };
  }
  body_ = std::make_unique<Body>(std::move(body));
  if (auto s = body_->Configure(); !s.ok()) return s;
  if (!config_.virtual_body) {
    auto cam = OpenFrameSource(config_.camera);
    if (!cam.ok()) return cam.status();
    camera_ = *std::move(cam);
  }
  LinkOptions o;
  o.server = config_.server;
  o.security = config_.security;
  auto token = net::TokenFrom(config_.token_file, "OLDEX_TOKEN");
  if (!token.ok()) return token.status();
  o.security.token = *token;
  o.buffer_limit = config_.buffer_limit;
  o.hello.set_robot_id(config_.robot_id);
  o.hello.set_session(config_.session);
  o.hello.set_software_version(kVersion);
  o.hello.set_virtual_body(config_.virtual_body);
  for (const JointChannel& j : config_.joints.joints()) o.hello.add_joint_names(j.joint);
  link_ = std::make_unique<LinkClient>(o, [this](const v1::ServerCommand& c) { return Handle(c); });
  link_->SetStatus(Status("ready"));
  return absl::OkStatus();
}

v1::RobotStatus Daemon::Status(const std::string& state) const {
  v1::RobotStatus s;
  s.set_state(state);
  for (const JointChannel& j : config_.joints.joints()) {
    if (!lost_.count(j.joint)) s.add_joint_names(j.joint);
  }
  return s;
}

absl::StatusOr<v1::JointSequence> Daemon::Perform(const v1::PerformCommand& c) {
  auto plan = api::FromProto(c.motion(), "motion");
  if (!plan.ok()) return plan.status();
  auto body = body_->Perform(*plan, c.frames_per_second(), lost_);
  if (!body.ok()) return body.status();
  body->robot_id = config_.robot_id;
  return api::ToProto(*body);
}

absl::StatusOr<std::uint64_t> Daemon::Observe(const v1::ObserveCommand& c) {
  if (c.frames() < 2) return absl::InvalidArgumentError("observe: frames must be at least 2");
  Sequencer sequencer(detector_);
  double start = 0, stop = 0;
  if (config_.virtual_body) {
    auto stage = api::FromProto(c.stage(), "stage");
    if (!stage.ok()) return stage.status();
    const std::size_t n = stage->angles.empty() ? 0 : stage->angles.front().size();
    if (n < 2) return absl::InvalidArgumentError("observe: the stage has fewer than 2 frames");
    // The stage's frames span the performance; its pace makes them `duration_s` long.
    const double fps = c.duration_s() > 0 ? static_cast<double>(n) / c.duration_s() : 15;
    sim::RenderOptions render = config_.render;
    {
      std::lock_guard lock(rng_mu_);
      render.seed = rng_();
    }
    auto source = StageSource(*std::move(stage), fps, render);
    while (auto f = source->Next()) sequencer.Add(f->t, f->image);
    stop = static_cast<double>(n - 1) / fps;
  } else {
    auto first = camera_->Next();
    if (!first && camera_->live()) {
      // A device that stopped giving frames (unplugged, reset) may be back: open it again.
      spdlog::warn("camera {} gives no frames; opening it again", camera_->describe());
      auto reopened = OpenFrameSource(config_.camera);
      if (reopened.ok()) {
        camera_ = *std::move(reopened);
        first = camera_->Next();
      }
    }
    if (!first) {
      return absl::UnavailableError(absl::StrCat(
          "camera ", camera_->describe(), " gives no frames (", camera_->unreadable(),
          " unreadable so far", camera_->live() ? "; opened again, still none" : "; it ended",
          "): nothing observed"));
    }
    start = first->t;
    stop = start + c.duration_s();
    sequencer.Add(first->t, first->image);
    while (auto f = camera_->Next()) {
      sequencer.Add(f->t, f->image);
      if (f->t >= stop) break;
    }
  }
  auto result = sequencer.Finish(start, stop, c.frames());
  if (!result.ok()) return result.status();
  behavior::JointSequence& s = result->sequence;
  for (std::size_t j = s.joints.size(); j-- > 0;) {
    if (lost_.count(s.joints[j])) {  // a damaged robot does not report the joint
      s.joints.erase(s.joints.begin() + static_cast<std::ptrdiff_t>(j));
      s.angles.erase(s.angles.begin() + static_cast<std::ptrdiff_t>(j));
    }
  }
  if (s.joints.empty()) return absl::FailedPreconditionError("observe: no joint left to report");
  s.label = c.behavior();
  s.iteration = c.iteration();
  auto ticket = link_->Send(api::ToProto(s));
  if (!ticket.ok()) return ticket.status();
  spdlog::info("observed {} (iteration {}): joints {}, {} frames seen, {} recorded", c.behavior(),
               c.iteration(), absl::StrJoin(s.joints, ","), result->frames_seen,
               result->frames_recorded);
  return link_->WaitAcked(*ticket, std::chrono::seconds(60));
}

v1::CommandDone Daemon::Handle(const v1::ServerCommand& command) {
  v1::CommandDone done;
  auto fail = [&](const absl::Status& s) {
    spdlog::error("command {} failed: {}", command.command_id(), s.ToString());
    done.set_error(std::string(s.message()));
  };
  if (command.has_perform()) {
    auto body = Perform(command.perform());
    if (!body.ok()) {
      fail(body.status());
    } else if (config_.virtual_body) {
      *done.mutable_body() = *std::move(body);
    }
  } else if (command.has_observe()) {
    auto id = Observe(command.observe());
    if (id.ok()) {
      done.set_sequence_id(*id);
    } else {
      fail(id.status());
    }
  } else if (command.has_damage()) {
    if (command.damage().repair() && !lost_.empty()) {
      spdlog::info("repaired: {} restored", absl::StrJoin(lost_, ","));
      lost_.clear();
    }
    for (const std::string& j : command.damage().lose_joints()) lost_.insert(j);
    if (!command.damage().lose_joints().empty()) {
      spdlog::warn("damaged: lost {}", absl::StrJoin(command.damage().lose_joints(), ","));
    }
    std::string state =
        lost_.empty() ? "ready" : absl::StrCat("damaged: lost ", absl::StrJoin(lost_, ","));
    {
      std::lock_guard lock(state_mu_);
      state_ = state;
    }
    link_->SetStatus(Status(state));
  }
  return done;
}

// Read sets `out` from n[key] if the key is there.  A key with no value (`key:`, `key: ~`)
// is an error, not the text "null" (or the default): leave the key out for the default.
template <typename T>
absl::Status Read(const YAML::Node& n, const std::string& key, T& out) {
  if (!n[key]) return absl::OkStatus();
  if (n[key].IsNull()) {
    return absl::InvalidArgumentError(
        absl::StrCat(key, ": no value (leave the key out for the default)"));
  }
  try {
    out = n[key].as<T>();
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(key, ": ", e.what()));
  }
  return absl::OkStatus();
}

absl::Status CheckKeys(const YAML::Node& n, const std::string& where,
                       const std::set<std::string>& known) {
  if (!n.IsMap()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where.empty() ? "the file" : where.substr(0, where.size() - 1),  // "tls."
                     " must be a mapping of keys to values"));
  }
  std::set<std::string> seen;
  for (const auto& kv : n) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, key, ": unknown key (known: ", absl::StrJoin(known, ", "), ")"));
    }
    // yaml-cpp keeps the first of two equal keys; which one was meant is not known.
    if (!seen.insert(key).second) {
      return absl::InvalidArgumentError(absl::StrCat(where, key, ": given twice"));
    }
  }
  return absl::OkStatus();
}

absl::Status ParseConfig(const YAML::Node& root, DaemonConfig& c) {
  if (auto s = CheckKeys(root, "",
                         {"robot_id", "server", "session", "camera", "serial", "dtr_low", "virtual",
                          "time_scale", "buffer_limit", "joints", "servo_error", "render", "tls",
                          "token_file", "allow_insecure"});
      !s.ok()) {
    return s;
  }
  for (auto s : {Read(root, "robot_id", c.robot_id), Read(root, "server", c.server),
                 Read(root, "session", c.session), Read(root, "camera", c.camera),
                 Read(root, "serial", c.serial), Read(root, "dtr_low", c.dtr_low),
                 Read(root, "virtual", c.virtual_body), Read(root, "time_scale", c.time_scale),
                 Read(root, "buffer_limit", c.buffer_limit), Read(root, "token_file", c.token_file),
                 Read(root, "allow_insecure", c.security.allow_insecure)}) {
    if (!s.ok()) return s;
  }
  if (const YAML::Node t = root["tls"]) {
    if (auto s = CheckKeys(t, "tls.", {"ca", "cert", "key", "server_name"}); !s.ok()) return s;
    for (auto s :
         {Read(t, "ca", c.security.ca_file), Read(t, "cert", c.security.cert_file),
          Read(t, "key", c.security.key_file), Read(t, "server_name", c.security.server_name)}) {
      if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("tls.", s.message()));
    }
  }
  if (root["joints"]) {
    auto m = JointMap::FromYaml(root["joints"]);
    if (!m.ok()) return m.status();
    c.joints = *std::move(m);
  }
  if (const YAML::Node e = root["servo_error"]) {
    if (auto s = CheckKeys(e, "servo_error.", {"scale", "noise", "seed", "sign"}); !s.ok())
      return s;
    for (auto s : {Read(e, "scale", c.servo_error.scale), Read(e, "noise", c.servo_error.noise),
                   Read(e, "seed", c.servo_error.seed), Read(e, "sign", c.servo_error.sign)}) {
      if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("servo_error.", s.message()));
    }
    for (const auto& [joint, sign] : c.servo_error.sign) {
      if (c.joints.Find(joint) == nullptr) {
        return absl::InvalidArgumentError(
            absl::StrCat("servo_error.sign.", joint, ": not a joint of the joint map"));
      }
      if (sign != 1 && sign != -1) {
        return absl::InvalidArgumentError(
            absl::StrCat("servo_error.sign.", joint, " is ", sign, "; 1 or -1"));
      }
    }
  }
  if (const YAML::Node r = root["render"]) {
    if (auto s = CheckKeys(r, "render.", {"noise", "blur"}); !s.ok()) return s;
    for (auto s : {Read(r, "noise", c.render.noise_sigma), Read(r, "blur", c.render.blur)}) {
      if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("render.", s.message()));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<DaemonConfig> LoadDaemonConfig(const std::string& path, DaemonConfig base) {
  DaemonConfig c = std::move(base);
  try {
    if (auto s = ParseConfig(YAML::LoadFile(path), c); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": ", s.message()));
    }
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
  return c;
}

absl::Status CheckDaemonConfig(const DaemonConfig& c) {
  if (c.robot_id.empty()) return absl::InvalidArgumentError("no robot id (--robot-id)");
  if (c.session.empty()) return absl::InvalidArgumentError("no session (--session)");
  if (auto s = util::ValidateName("robot id", c.robot_id); !s.ok()) return s;
  if (auto s = util::ValidateName("session name", c.session); !s.ok()) return s;
  if (!c.virtual_body && c.serial.empty()) {
    return absl::InvalidArgumentError("no serial device (--serial), and not --virtual");
  }
  if (!c.virtual_body && c.camera.empty()) {
    return absl::InvalidArgumentError("no camera (--camera), and not --virtual");
  }
  if (!(c.time_scale > 0 && c.time_scale <= 1000)) {
    return absl::InvalidArgumentError("time_scale must be in (0, 1000]");
  }
  if (!c.virtual_body && c.time_scale != 1) {
    return absl::InvalidArgumentError("time_scale is for virtual bodies; a real robot runs at 1");
  }
  if (!sim::IsBlurKernel(c.render.blur)) {
    return absl::InvalidArgumentError("render.blur must be 0 or an odd number up to 99");
  }
  if (!sim::IsNoiseSigma(c.render.noise_sigma)) {
    return absl::InvalidArgumentError("render.noise must be from 0 to 255 grey levels");
  }
  net::ClientSecurity security = c.security;
  auto token = net::TokenFrom(c.token_file, "OLDEX_TOKEN");
  if (!token.ok()) return token.status();
  security.token = *token;
  if (auto channel = net::OpenChannel(c.server, security); !channel.ok()) return channel.status();
  return absl::OkStatus();
}

util::ExitCode RunDaemon(const DaemonConfig& config) {
  auto fail = [](const absl::Status& s, util::ExitCode code) {
    spdlog::critical("{}", std::string(s.message()));
    return code;
  };
  if (auto s = CheckDaemonConfig(config); !s.ok()) return fail(s, util::kExitUsage);
  Daemon daemon(config);
  // The body: its serial line and camera, opened and started.
  if (auto s = daemon.Init(); !s.ok()) return fail(s, util::kExitUnreachable);
  if (auto s = daemon.body().Activate(); !s.ok()) return fail(s, util::kExitUnreachable);
  daemon.link().Start();
  spdlog::info("robot {} ({} body) serving session {} via {}", config.robot_id,
               config.virtual_body ? "virtual" : "real", config.session, config.server);
  std::printf("running as %s\n", config.robot_id.c_str());  // the ready line, for scripts
  std::fflush(stdout);
  const sigset_t signals = util::StopSignals();  // blocked by the caller
  std::mutex mu;
  std::condition_variable cv;
  bool stopping = false;
  std::thread watch([&] {
    daemon.WatchLine([&](std::chrono::milliseconds wait) {
      std::unique_lock lock(mu);
      return cv.wait_for(lock, wait, [&] { return stopping; });
    });
  });
  // Until a signal, or until the server refuses this robot for good.
  const timespec poll{0, 200'000'000};
  while (sigtimedwait(&signals, nullptr, &poll) < 0 && daemon.link().refusal().ok()) {
  }
  const absl::Status refusal = daemon.link().refusal();
  {
    std::lock_guard lock(mu);
    stopping = true;
  }
  cv.notify_all();
  watch.join();
  const LinkStats st = daemon.link().stats();
  spdlog::info("stopping: {} observations acknowledged, {} refused, {} unacknowledged", st.acked,
               st.rejected, st.unacked);
  if (auto s = daemon.body().Deactivate(); !s.ok()) {  // after the command in flight
    return fail(s, util::kExitUnreachable);
  }
  daemon.link().Stop();
  if (auto s = daemon.body().Cleanup(); !s.ok()) return fail(s, util::kExitUnreachable);
  return refusal.ok() ? util::kExitDone : fail(refusal, util::kExitRefused);
}

}  // namespace oldex::robotd
