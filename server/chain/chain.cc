#include "server/chain/chain.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <future>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/behavior/catalog.h"
#include "common/behavior/joint_sequence.h"

namespace oldex::server {

struct Chains::Run {
  std::atomic<bool> stop{false};
  std::thread thread;
  mutable std::mutex mu;
  v1::Chain chain;  // guarded by mu

  v1::Chain Status() const {
    std::lock_guard lock(mu);
    return chain;
  }
};

namespace {

bool Running(v1::ChainState s) {
  return s == v1::CHAIN_STATE_RUNNING || s == v1::CHAIN_STATE_PAUSED;
}
// The default pace, 5 frames/s (a 15-frame behaviour takes 3 s).  KRS-784 servos turn about
// 360°/s (the speed table of docs/rcb1.md §1.3), and the catalog's curl frames bend the elbow ~110°
// for one frame: at 15 frames/s the servos cover a quarter of that before they turn back, at 5 most
// of it, so the behaviours stay distinguishable on a real robot's pace.
constexpr double kDefaultFramesPerSecond = 5;
// How long a robot may be offline (mid-chain, or reconnecting after a restart) before the chain
// fails: long enough for a daemon or a host to restart, short of waiting forever.
constexpr double kDefaultOfflineTimeoutS = 600;

const behavior::BehaviorTemplate* FindBehavior(const std::string& name) {
  for (const behavior::BehaviorTemplate& b : behavior::PaperBehaviors()) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

v1::JointSequence TemplateMotion(const behavior::BehaviorTemplate& b) {
  v1::JointSequence m;
  m.set_label(b.name);
  m.add_joint_names("theta2");
  m.add_joint_names("theta3");
  for (std::size_t f = 0; f < b.theta2.size(); ++f) {
    v1::Frame* frame = m.add_frames();
    frame->add_positions_deg(b.theta2[f]);
    frame->add_positions_deg(b.theta3[f]);
  }
  return m;
}

// Deviation accumulates how far observations are from the catalog's templates.
struct Deviation {
  double sum = 0, max = 0;
  std::size_t n = 0;
  std::set<std::string> joints;

  void Add(const v1::JointSequence& observed, const behavior::BehaviorTemplate& t) {
    for (int j = 0; j < observed.joint_names_size(); ++j) {
      const std::string& name = observed.joint_names(j);
      const std::vector<double>* truth = name == "theta2"   ? &t.theta2
                                         : name == "theta3" ? &t.theta3
                                                            : nullptr;
      if (!truth) continue;
      joints.insert(name);
      for (int f = 0; f < observed.frames_size() && f < static_cast<int>(truth->size()); ++f) {
        const v1::Frame& frame = observed.frames(f);
        const auto& miss = frame.missing_joints();
        if (std::find(miss.begin(), miss.end(), static_cast<std::uint32_t>(j)) != miss.end()) {
          continue;
        }
        const double e = std::abs(frame.positions_deg(j) - (*truth)[static_cast<std::size_t>(f)]);
        sum += e;
        max = std::max(max, e);
        ++n;
      }
    }
  }
};

}  // namespace

// Progress: where a chain is, rebuilt from its session's log (Chains::Rebuild).
struct Chains::Progress {
  int next_repetition = 1;
  std::vector<v1::RepetitionSummary> done;
  std::map<std::string, std::map<std::string, v1::JointSequence>> plans;  // robot, behaviour
  std::set<std::string> observed;  // behaviours of next_repetition already observed
  Deviation deviation;             // of next_repetition's observations so far
};

namespace {

absl::Status CheckRequest(const v1::StartChainRequest& r) {
  if (r.robots().empty()) return absl::InvalidArgumentError("robots: at least one robot");
  for (int i = 0; i < r.robots_size(); ++i) {
    if (auto s = ValidateName("robot id", r.robots(i)); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("robots[", i, "]: ", s.message()));
    }
  }
  for (int i = 0; i < r.behaviors_size(); ++i) {
    if (!FindBehavior(r.behaviors(i))) {
      std::vector<std::string> known;
      for (const auto& b : behavior::PaperBehaviors()) known.push_back(b.name);
      return absl::InvalidArgumentError(absl::StrCat("behaviors[", i, "] '", r.behaviors(i),
                                                     "' is not in the catalog (",
                                                     absl::StrJoin(known, ", "), ")"));
    }
  }
  if (r.repetitions() < 0 || r.repetitions() > 10000) {
    return absl::InvalidArgumentError(
        absl::StrCat("repetitions is ", r.repetitions(), "; 1 to 10000 (0 = 20)"));
  }
  if (!std::isfinite(r.frames_per_second()) || r.frames_per_second() < 0 ||
      r.frames_per_second() > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("frames_per_second: 0 (= ", kDefaultFramesPerSecond, ") to 1000"));
  }
  if (!std::isfinite(r.command_timeout_s()) || r.command_timeout_s() < 0 ||
      r.command_timeout_s() > 3600) {
    return absl::InvalidArgumentError("command_timeout_s: 0 (= 30) to 3600");
  }
  if (!std::isfinite(r.offline_timeout_s()) || r.offline_timeout_s() < 0 ||
      r.offline_timeout_s() > 86400) {
    return absl::InvalidArgumentError("offline_timeout_s: 0 (= 600) to 86400");
  }
  for (int i = 0; i < r.damage_size(); ++i) {
    const v1::DamageSpec& d = r.damage(i);
    if (std::find(r.robots().begin(), r.robots().end(), d.robot_id()) == r.robots().end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("damage[", i, "]: robot '", d.robot_id(), "' is not in the chain"));
    }
    if (d.joint().empty())
      return absl::InvalidArgumentError(absl::StrCat("damage[", i, "]: no joint"));
    if (d.repetition() < 1) {
      return absl::InvalidArgumentError(
          absl::StrCat("damage[", i, "]: repetition is ", d.repetition(), "; 1-based"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

// Runner runs one chain on its thread: resume (after a restart), repair, then each repetition
// (its damage, each behaviour taught, the iteration ended), then the record of its end.
class Chains::Runner {
 public:
  Runner(Chains& chains, Run& run, std::shared_ptr<Session> session)
      : chains_(chains),
        run_(run),
        session_(std::move(session)),
        spec_(run.Status().spec()),
        base_(run.Status().first_iteration()),
        command_timeout_(Millis(spec_.command_timeout_s())),
        // (A record written before the field existed has 0: the default.)
        offline_s_(spec_.offline_timeout_s() > 0 ? spec_.offline_timeout_s()
                                                 : kDefaultOfflineTimeoutS) {}

  void Execute(bool resume) {
    Progress progress;
    if (resume) {
      std::optional<Progress> resumed = Resume();
      if (!resumed) return;
      progress = *std::move(resumed);
    }
    // Repair before the first repetition (also when a restart came before it began).
    if (spec_.repair() && progress.next_repetition == 1 && !Repair()) return;
    for (int r = progress.next_repetition; r <= spec_.repetitions(); ++r) {
      if (run_.stop)
        return Finish(v1::CHAIN_STATE_STOPPED, absl::StrCat("stopped at repetition ", r));
      if (!Repetition(r, progress)) return;
    }
    Finish(v1::CHAIN_STATE_DONE, absl::StrCat(spec_.repetitions(), " repetitions done"));
  }

 private:
  static std::chrono::milliseconds Millis(double seconds) {
    return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000));
  }
  std::string Teacher(int r) const { return spec_.robots((r - 1) % spec_.robots_size()); }
  std::string Student(int r) const { return spec_.robots(r % spec_.robots_size()); }
  std::set<std::string> Robots() const { return {spec_.robots().begin(), spec_.robots().end()}; }

  // Update changes the chain's status and tells the session's watchers.  Their copy carries
  // only the latest repetition summary (GetChain has them all), so a long chain's events stay
  // small.
  template <typename Change>
  void Update(Change&& change) {
    v1::Chain now;
    {
      std::lock_guard lock(run_.mu);
      change(run_.chain);
      now = run_.chain;
    }
    if (now.done_size() > 1) now.mutable_done()->DeleteSubrange(0, now.done_size() - 1);
    session_->PublishChain(now);
  }
  void SetState(v1::ChainState state, const std::string& message) {
    Update([&](v1::Chain& c) {
      c.set_state(state);
      c.set_message(message);
    });
  }

  // Finish ends the chain in `state` and records its end (a server that is stopping leaves
  // the record "running", to be resumed).
  void Finish(v1::ChainState state, const std::string& message) {
    SetState(state, message);
    if (state == v1::CHAIN_STATE_FAILED) {
      spdlog::error("chain on session {}: {}", spec_.session(), message);
    } else {
      spdlog::info("chain on session {}: {}", spec_.session(), message);
    }
    if (state == v1::CHAIN_STATE_STOPPED && chains_.shutting_down_) return;
    if (auto st = chains_.store_.SaveChain(session_->id(), run_.Status().SerializeAsString());
        !st.ok()) {
      spdlog::error("chain on session {}: its end not recorded (a restart resumes it): {}",
                    spec_.session(), st.ToString());
    }
  }
  // Fail ends the chain on a step that failed: STOPPED if it was asked to stop meanwhile.
  void Fail(const std::string& message) {
    Finish(run_.stop ? v1::CHAIN_STATE_STOPPED : v1::CHAIN_STATE_FAILED, message);
  }

  // WaitOnline: the robot's connection once it is online; null if the chain is stopped first
  // or the robot stays offline for offline_timeout_s (then `*gone` says so).
  std::shared_ptr<RobotConnection> WaitOnline(const std::string& robot_id, absl::Status* gone) {
    const auto deadline = std::chrono::steady_clock::now() + Millis(offline_s_);
    std::shared_ptr<RobotConnection> robot;
    while (!run_.stop &&
           !(robot = chains_.robots_.WaitFor(robot_id, std::chrono::milliseconds(200)))) {
      if (std::chrono::steady_clock::now() >= deadline) {
        *gone = absl::DeadlineExceededError(
            absl::StrCat("robot ", robot_id, " was offline for ", offline_s_, " s"));
        break;
      }
    }
    return robot;
  }

  // Ask sends a command to a robot and waits for its answer; while the robot is offline the
  // chain is PAUSED and the command is sent again once it is back (within offline_timeout_s).
  absl::StatusOr<v1::CommandDone> Ask(const std::string& robot_id,
                                      const v1::ServerCommand& command) {
    while (!run_.stop) {
      std::shared_ptr<RobotConnection> robot = chains_.robots_.Get(robot_id);
      if (!robot) {
        std::string was;
        Update([&](v1::Chain& c) {
          was = c.message();
          c.set_state(v1::CHAIN_STATE_PAUSED);
          c.set_message(absl::StrCat("paused: robot ", robot_id, " is offline; waiting for it"));
        });
        spdlog::warn("chain on session {}: robot {} is offline; paused", spec_.session(), robot_id);
        absl::Status gone;
        robot = WaitOnline(robot_id, &gone);
        if (!gone.ok()) return gone;
        if (!robot) break;
        SetState(v1::CHAIN_STATE_RUNNING, was);
        spdlog::info("chain on session {}: robot {} is back; resumed", spec_.session(), robot_id);
      }
      auto done = robot->Command(command, command_timeout_, &run_.stop);
      if (done.ok() || done.status().code() != absl::StatusCode::kUnavailable) return done;
      // Its stream failed before the server dropped it: give the link a moment to go.
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return absl::CancelledError("stopped");
  }

  // Resume waits for every robot to reconnect and re-send what it holds unacknowledged, and
  // only then reads from the log what the chain still needs; nullopt once the chain finished.
  std::optional<Progress> Resume() {
    for (const std::string& id : Robots()) {
      std::shared_ptr<RobotConnection> robot = chains_.robots_.Get(id);
      if (!robot) {
        SetState(v1::CHAIN_STATE_PAUSED,
                 absl::StrCat("resuming: waiting for robot ", id, " to reconnect"));
        absl::Status gone;
        robot = WaitOnline(id, &gone);
        if (!gone.ok()) {
          Finish(v1::CHAIN_STATE_FAILED,
                 absl::StrCat("cannot resume: ", gone.message(), " after the restart"));
          return std::nullopt;
        }
      }
      if (!robot) {
        Finish(v1::CHAIN_STATE_STOPPED, "stopped while resuming");
        return std::nullopt;
      }
      if (!robot->WaitResent(std::chrono::seconds(10))) {
        spdlog::warn("chain on session {}: robot {} did not re-send all it held within 10 s",
                     spec_.session(), id);
      }
    }
    auto rebuilt = chains_.Rebuild(*session_, run_.Status());
    if (!rebuilt.ok()) {
      Finish(v1::CHAIN_STATE_FAILED, absl::StrCat("cannot resume: ", rebuilt.status().message()));
      return std::nullopt;
    }
    Update([&](v1::Chain& c) {
      c.clear_done();
      for (const auto& d : rebuilt->done) *c.add_done() = d;
      c.set_state(v1::CHAIN_STATE_RUNNING);
      c.set_message(absl::StrCat("resumed at repetition ", rebuilt->next_repetition));
    });
    spdlog::info("chain on session {}: resumed at repetition {} ({} of its behaviours observed)",
                 spec_.session(), rebuilt->next_repetition, rebuilt->observed.size());
    return *std::move(rebuilt);
  }

  // Repair repairs every robot; false once the chain finished.
  bool Repair() {
    for (const std::string& id : Robots()) {
      v1::ServerCommand c;
      c.mutable_damage()->set_repair(true);
      if (auto done = Ask(id, c); !done.ok()) {
        Fail(absl::StrCat("repair of ", id, ": ", done.status().message()));
        return false;
      }
      spdlog::info("chain on session {}: robot {} repaired", spec_.session(), id);
    }
    return true;
  }

  // Damage applies repetition r's damage entries; false once the chain finished.
  bool Damage(int r) {
    for (const v1::DamageSpec& d : spec_.damage()) {
      if (d.repetition() != r) continue;
      v1::ServerCommand c;
      c.mutable_damage()->add_lose_joints(d.joint());
      if (auto done = Ask(d.robot_id(), c); !done.ok()) {
        Fail(absl::StrCat("damage of ", d.robot_id(), ": ", done.status().message()));
        return false;
      }
      spdlog::info("chain on session {}: robot {} lost {} at repetition {}", spec_.session(),
                   d.robot_id(), d.joint(), r);
    }
    return true;
  }

  // Teach: the teacher performs `plan`, the student observes it; the observation the server
  // trained and acknowledged, or nullopt once the chain finished (a command failed, or the
  // observation the student reported never arrived).
  std::optional<v1::JointSequence> Teach(int r, const std::string& name,
                                         const v1::JointSequence& plan) {
    const std::string teacher = Teacher(r), student = Student(r);
    v1::ServerCommand perform;
    *perform.mutable_perform()->mutable_motion() = plan;
    perform.mutable_perform()->set_frames_per_second(spec_.frames_per_second());
    v1::ServerCommand observe;
    v1::ObserveCommand* o = observe.mutable_observe();
    o->set_behavior(name);
    o->set_iteration(base_ + r);
    o->set_frames(behavior::kDefaultFrames);
    o->set_duration_s(plan.frames_size() / spec_.frames_per_second());

    std::shared_ptr<RobotConnection> s = chains_.robots_.Get(student);
    absl::StatusOr<v1::CommandDone> seen = absl::UnavailableError("not asked");
    if (s && !s->hello().virtual_body()) {
      // A real camera sees the teacher while it performs.
      auto watching = std::async(std::launch::async, [&] { return Ask(student, observe); });
      auto performed = Ask(teacher, perform);
      seen = watching.get();
      if (!performed.ok()) seen = performed.status();
    } else {
      // A virtual camera renders the poses the teacher's servos held.
      auto performed = Ask(teacher, perform);
      if (performed.ok()) {
        *o->mutable_stage() = performed->body();
        seen = Ask(student, observe);
      } else {
        seen = performed.status();
      }
    }
    const std::string where = absl::StrCat("repetition ", r, ", ", name, ": ");
    if (!seen.ok()) {
      Fail(where + std::string(seen.status().message()));
      return std::nullopt;
    }
    std::shared_ptr<RobotConnection> now = chains_.robots_.Get(student);
    std::optional<v1::JointSequence> observed =
        now ? now->Observation(seen->sequence_id()) : std::nullopt;
    if (!observed) {
      Finish(v1::CHAIN_STATE_FAILED,
             absl::StrCat(where, student, " reported observation ", seen->sequence_id(),
                          " but the server did not receive it"));
    }
    return observed;
  }

  // Repetition r: its damage, each behaviour taught (those a resumed chain already has are
  // skipped), then the session's iteration ends; false once the chain finished.
  bool Repetition(int r, Progress& progress) {
    if (!Damage(r)) return false;
    const std::string teacher = Teacher(r), student = Student(r);
    Deviation deviation = r == progress.next_repetition ? progress.deviation : Deviation();
    for (const std::string& name : spec_.behaviors()) {
      if (r == progress.next_repetition && progress.observed.count(name)) continue;  // resumed
      Update([&](v1::Chain& c) {
        c.set_repetition(r);
        c.set_behavior(name);
        c.set_message(
            absl::StrCat("repetition ", r, ": ", teacher, " performs ", name, " for ", student));
      });
      const behavior::BehaviorTemplate& truth = *FindBehavior(name);
      const auto& plan = progress.plans[teacher];
      const auto it = plan.find(name);
      auto observed = Teach(r, name, it == plan.end() ? TemplateMotion(truth) : it->second);
      if (!observed) return false;
      deviation.Add(*observed, truth);
      progress.plans[student][name] = *std::move(observed);
    }
    return EndRepetition(r, deviation);
  }

  // EndRepetition ends the session's iteration and records the repetition's summary.
  bool EndRepetition(int r, const Deviation& deviation) {
    v1::TrainRequest end;
    end.set_session(spec_.session());
    end.set_end_iteration(base_ + r);
    auto ended = session_->Train(end, chains_.store_);
    if (!ended.ok()) {
      Finish(v1::CHAIN_STATE_FAILED,
             absl::StrCat("ending iteration ", base_ + r, ": ", ended.status().message()));
      return false;
    }
    const double mean = deviation.n ? deviation.sum / static_cast<double>(deviation.n) : 0;
    Update([&](v1::Chain& c) {
      v1::RepetitionSummary* d = c.add_done();
      d->set_repetition(r);
      d->set_teacher(Teacher(r));
      d->set_student(Student(r));
      d->set_mean_abs_error_deg(mean);
      d->set_max_abs_error_deg(deviation.max);
      for (const std::string& j : deviation.joints) d->add_joint_names(j);
      c.set_message(absl::StrCat("repetition ", r, " done"));
    });
    spdlog::info("chain on session {}: repetition {} done ({} -> {}, mean error {:.2f} deg)",
                 spec_.session(), r, Teacher(r), Student(r), mean);
    return true;
  }

  Chains& chains_;
  Run& run_;
  const std::shared_ptr<Session> session_;
  const v1::StartChainRequest spec_;
  const int base_;
  const std::chrono::milliseconds command_timeout_;
  const double offline_s_;
};

Chains::~Chains() { StopAll(); }

absl::Status Chains::CheckRobots(const v1::StartChainRequest& request) const {
  // Each robot looked up once: one that leaves meanwhile is still the connection checked here.
  std::map<std::string, std::shared_ptr<RobotConnection>> connected;
  for (const std::string& id : request.robots()) {
    const std::shared_ptr<RobotConnection> robot = robots_.Get(id);
    if (!robot) {
      std::vector<std::string> online;
      for (const v1::Robot& r : robots_.List()) {
        if (r.session() == request.session()) online.push_back(r.robot_id());
      }
      return absl::FailedPreconditionError(absl::StrCat(
          "robot '", id, "' is not connected (connected to session '", request.session(),
          "': ", online.empty() ? "none" : absl::StrJoin(online, ", "), ")"));
    }
    if (robot->hello().session() != request.session()) {
      return absl::FailedPreconditionError(
          absl::StrCat("robot '", id, "' is connected to session '", robot->hello().session(),
                       "', not '", request.session(), "'"));
    }
    connected[id] = robot;
  }
  for (int i = 0; i < request.damage_size(); ++i) {
    const v1::DamageSpec& d = request.damage(i);
    const auto& joints = connected.at(d.robot_id())->hello().joint_names();  // CheckRequest: in it
    if (std::find(joints.begin(), joints.end(), d.joint()) == joints.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("damage[", i, "]: robot '", d.robot_id(), "' has no joint '", d.joint(),
                       "' (its joints: ", absl::StrJoin(joints, ", "), ")"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Chain> Chains::Start(const v1::StartChainRequest& request) {
  if (auto s = CheckRequest(request); !s.ok()) return s;
  auto session = sessions_.Get(request.session());
  if (!session.ok()) return session.status();
  if ((*session)->config().frames_per_sequence() != behavior::kDefaultFrames) {
    return absl::FailedPreconditionError(absl::StrCat(
        "session '", request.session(), "' has ", (*session)->config().frames_per_sequence(),
        " frames per sequence; the catalog's behaviours are ", behavior::kDefaultFrames));
  }
  v1::StartChainRequest spec = request;
  if (spec.behaviors().empty()) {
    for (const auto& b : behavior::PaperBehaviors()) spec.add_behaviors(b.name);
  }
  if (spec.repetitions() == 0) spec.set_repetitions(20);
  if (spec.frames_per_second() == 0) spec.set_frames_per_second(kDefaultFramesPerSecond);
  if (spec.command_timeout_s() == 0) spec.set_command_timeout_s(30);
  if (spec.offline_timeout_s() == 0) spec.set_offline_timeout_s(kDefaultOfflineTimeoutS);

  std::lock_guard lock(mu_);
  const auto existing = runs_.find(spec.session());
  if (existing != runs_.end() && existing->second->thread.joinable()) {
    const v1::Chain c = existing->second->Status();
    if (c.state() == v1::CHAIN_STATE_RUNNING || c.state() == v1::CHAIN_STATE_PAUSED) {
      return absl::AlreadyExistsError(
          absl::StrCat("a chain is already running on session '", spec.session(), "'"));
    }
    existing->second->thread.join();
  }
  if (auto s = CheckRobots(spec); !s.ok()) return s;
  auto run = std::make_shared<Run>();
  run->chain.set_session(spec.session());
  run->chain.set_state(v1::CHAIN_STATE_RUNNING);
  run->chain.set_message("starting");
  *run->chain.mutable_spec() = spec;
  run->chain.set_first_iteration((*session)->snapshot()->iterations_ended);
  // Recorded before it starts: a server that dies from here on resumes it.
  if (auto st = store_.SaveChain((*session)->id(), run->chain.SerializeAsString()); !st.ok()) {
    return st;
  }
  runs_[spec.session()] = run;
  Launch(run, *session, false);
  spdlog::info("chain on session {}: {} repetitions of {} behaviours, robots {}", spec.session(),
               spec.repetitions(), spec.behaviors_size(), absl::StrJoin(spec.robots(), ","));
  return run->Status();
}

absl::StatusOr<v1::Chain> Chains::Stop(const std::string& session) {
  std::shared_ptr<Run> run;
  {
    std::lock_guard lock(mu_);
    auto it = runs_.find(session);
    if (it != runs_.end()) {
      run = it->second;
      run->stop = true;
      if (run->thread.joinable()) run->thread.join();
    }
  }
  if (!run) return Get(session);  // none has run here since the start: nothing to stop
  return run->Status();
}

absl::StatusOr<v1::Chain> Chains::Get(const std::string& session) const {
  {
    std::lock_guard lock(mu_);
    auto it = runs_.find(session);
    if (it != runs_.end()) return it->second->Status();
  }
  // Not run since this server started: the stored record of the session's latest chain.
  auto s = sessions_.Get(session);
  if (!s.ok()) return s.status();
  auto record = store_.LoadChain((*s)->id());
  if (!record.ok()) return record.status();
  v1::Chain chain;
  if (!record->has_value()) {
    return absl::NotFoundError(absl::StrCat("no chain has run on session '", session, "'"));
  }
  if (!chain.ParseFromString(**record)) {
    return absl::DataLossError(
        absl::StrCat("session '", session, "': its chain record is unreadable"));
  }
  if (Running(chain.state())) {  // e.g. a session this server took over from another
    chain.set_message(absl::StrCat(chain.message(), " (as recorded; not running on this server)"));
  }
  return chain;
}

void Chains::Launch(const std::shared_ptr<Run>& run, const std::shared_ptr<Session>& session,
                    bool resume) {
  run->thread =
      std::thread([this, run, session, resume] { Runner(*this, *run, session).Execute(resume); });
}

int Chains::ResumeAll() {
  int resumed = 0;
  for (const std::shared_ptr<Session>& session : sessions_.List()) {
    auto record = store_.LoadChain(session->id());
    if (!record.ok()) {
      spdlog::error("session '{}': chain record unreadable: {}", session->name(),
                    record.status().ToString());
      continue;
    }
    v1::Chain chain;
    if (!record->has_value() || !chain.ParseFromString(**record) || !Running(chain.state())) {
      continue;
    }
    auto run = std::make_shared<Run>();
    chain.set_message("resuming after a restart");
    run->chain = chain;
    std::lock_guard lock(mu_);
    runs_[session->name()] = run;
    Launch(run, session, true);
    ++resumed;
  }
  return resumed;
}

absl::StatusOr<Chains::Progress> Chains::Rebuild(const Session& session, const v1::Chain& chain) {
  const v1::StartChainRequest& spec = chain.spec();
  const int base = chain.first_iteration(), n = spec.robots_size();
  std::map<int, Deviation> deviation;             // by repetition
  std::map<int, std::set<std::string>> observed;  // by repetition: behaviours the student saw
  int ended = 0;
  Progress p;
  auto read = store_.ReadLog(session.id(), 0, [&](const LogRecord& r) -> absl::Status {
    if (r.end_iteration > base && r.end_iteration <= base + spec.repetitions()) {
      ended = std::max(ended, r.end_iteration - base);
    }
    if (!r.sequence) return absl::OkStatus();
    v1::JointSequence seq;
    if (!seq.ParseFromString(r.sequence->payload)) return absl::OkStatus();
    const int rep = static_cast<int>(seq.iteration()) - base;
    const behavior::BehaviorTemplate* truth = FindBehavior(seq.label());
    if (rep < 1 || rep > spec.repetitions() || !truth || seq.robot_id() != spec.robots(rep % n)) {
      return absl::OkStatus();
    }
    deviation[rep].Add(seq, *truth);
    observed[rep].insert(seq.label());
    p.plans[seq.robot_id()][seq.label()] = seq;  // the log's order: the latest wins
    return absl::OkStatus();
  });
  if (!read.ok()) return read;
  for (int rep = 1; rep <= ended; ++rep) {
    const Deviation& d = deviation[rep];
    v1::RepetitionSummary& s = p.done.emplace_back();
    s.set_repetition(rep);
    s.set_teacher(spec.robots((rep - 1) % n));
    s.set_student(spec.robots(rep % n));
    s.set_mean_abs_error_deg(d.n ? d.sum / static_cast<double>(d.n) : 0);
    s.set_max_abs_error_deg(d.max);
    for (const std::string& j : d.joints) s.add_joint_names(j);
  }
  p.next_repetition = ended + 1;
  p.observed = observed[ended + 1];
  p.deviation = deviation[ended + 1];
  return p;
}

void Chains::StopAll() {
  shutting_down_ = true;
  std::lock_guard lock(mu_);
  for (auto& [name, run] : runs_) run->stop = true;
  for (auto& [name, run] : runs_) {
    if (run->thread.joinable()) run->thread.join();
  }
}

}  // namespace oldex::server
