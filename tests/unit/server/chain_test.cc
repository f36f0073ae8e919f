// The chain runner without processes or sockets: Sessions on a real SQLite file, and robots in
// this process that answer the server's commands as oldex-robotd does with a virtual body — a
// Perform reports the poses its servos held (the motion itself), an Observe reports what the
// student saw of the stage it was given, offset by that robot's own error.  Because each
// robot adds a known error, what the chain hands on from robot to robot is checked exactly.
#include "server/chain/chain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_join.h"
#include "common/behavior/catalog.h"
#include "server/sessions/convert.h"
#include "tests/testing/sqlite_scratch.h"
#include "tests/testing/wait.h"

namespace oldex::server {
namespace {

// InProcessRobot: a virtual-bodied robot whose observations read every joint `error_deg` too
// high.  It answers commands on its own thread, trains its observations through
// TrainObservations (what RobotLink does), and can be told to drop its link instead of
// answering its n-th Perform.
class InProcessRobot final : public RobotChannel {
 public:
  InProcessRobot(std::string id, std::shared_ptr<Session> session, Store& store,
                 RobotRegistry& robots, double error_deg)
      : id_(std::move(id)),
        session_(std::move(session)),
        store_(store),
        robots_(robots),
        error_deg_(error_deg),
        thread_([this] { Loop(); }) {}
  ~InProcessRobot() override {
    {
      std::lock_guard lock(mu_);
      quit_ = true;
      cv_.notify_all();
    }
    thread_.join();
    Disconnect();
  }

  void Connect() {
    v1::RobotHello hello;
    hello.set_robot_id(id_);
    hello.set_session(session_->name());
    hello.add_joint_names("theta2");
    hello.add_joint_names("theta3");
    hello.set_virtual_body(true);
    auto connection = std::make_shared<RobotConnection>(hello, "in-process", *this);
    {
      std::lock_guard lock(mu_);
      connection_ = connection;
    }
    robots_.Add(connection);
  }
  void Disconnect() {
    std::shared_ptr<RobotConnection> connection;
    {
      std::lock_guard lock(mu_);
      connection.swap(connection_);
    }
    if (connection) robots_.Remove(connection);
  }
  // DropLinkAtPerform: instead of answering its n-th Perform (1-based), the robot disconnects.
  void DropLinkAtPerform(int n) {
    std::lock_guard lock(mu_);
    drop_at_perform_ = n;
  }
  bool dropped() const {
    std::lock_guard lock(mu_);
    return dropped_;
  }
  // performed: the motions it was asked to perform, in order.
  std::vector<v1::JointSequence> performed() const {
    std::lock_guard lock(mu_);
    return performed_;
  }

  bool Write(const v1::ServerCommand& command) override {
    std::lock_guard lock(mu_);
    inbox_.push_back(command);
    cv_.notify_all();
    return true;
  }
  void Cancel() override {}

 private:
  void Loop() {
    for (;;) {
      v1::ServerCommand command;
      std::shared_ptr<RobotConnection> connection;
      {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return quit_ || !inbox_.empty(); });
        if (quit_) return;
        command = inbox_.front();
        inbox_.pop_front();
        connection = connection_;
      }
      if (connection) Answer(command, *connection);
    }
  }

  void Answer(const v1::ServerCommand& command, RobotConnection& connection) {
    v1::CommandDone done;
    done.set_command_id(command.command_id());
    if (command.has_perform()) {
      bool drop = false;
      {
        std::lock_guard lock(mu_);
        performed_.push_back(command.perform().motion());
        if (static_cast<int>(performed_.size()) == drop_at_perform_) drop = dropped_ = true;
      }
      if (drop) return Disconnect();
      *done.mutable_body() = command.perform().motion();
    } else if (command.has_observe()) {
      const v1::ObserveCommand& o = command.observe();
      v1::JointSequence seen = o.stage();
      seen.set_label(o.behavior());
      seen.set_iteration(o.iteration());
      seen.set_sequence_id(++next_sequence_);
      seen.set_robot_id(id_);
      for (v1::Frame& f : *seen.mutable_frames()) {
        for (double& p : *f.mutable_positions_deg()) p += error_deg_;
      }
      const ObservationAnswers answers = TrainObservations(*session_, store_, connection, {seen});
      connection.Answered();
      if (!answers.error.ok()) {
        done.set_error(std::string(answers.error.message()));
      } else if (!answers.answered.at(0).ack.rejected().empty()) {
        done.set_error(answers.answered[0].ack.rejected());
      }
      done.set_sequence_id(seen.sequence_id());
    }
    connection.Done(done);
  }

  const std::string id_;
  const std::shared_ptr<Session> session_;
  Store& store_;
  RobotRegistry& robots_;
  const double error_deg_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<v1::ServerCommand> inbox_;
  std::shared_ptr<RobotConnection> connection_;
  std::vector<v1::JointSequence> performed_;
  int drop_at_perform_ = 0;
  bool dropped_ = false;
  bool quit_ = false;
  std::uint64_t next_sequence_ = 0;  // used by the robot's thread only
  std::thread thread_;               // last: it starts once everything above is ready
};

// A session "s" on a fresh SQLite file, robots a (+1° of error) and b (+2°) connected to it.
class ChainTest : public testing::SqliteScratch {
 protected:
  void SetUp() override {
    SqliteScratch::SetUp();
    if (HasFatalFailure()) return;
    sessions_ = std::make_unique<Sessions>(*store_, Limits{});
    auto session = sessions_->Create("s", v1::SessionConfig());
    ASSERT_TRUE(session.ok()) << session.status();
    session_ = *session;
    chains_ = std::make_unique<Chains>(*sessions_, *store_, robots_);
    a_ = std::make_unique<InProcessRobot>("a", session_, *store_, robots_, 1.0);
    b_ = std::make_unique<InProcessRobot>("b", session_, *store_, robots_, 2.0);
    a_->Connect();
    b_->Connect();
  }
  void TearDown() override {
    chains_.reset();
    a_.reset();
    b_.reset();
    sessions_.reset();
    SqliteScratch::TearDown();
  }

  // Request: robots a and b, `repetitions` of the first two catalog behaviours.
  v1::StartChainRequest Request(int repetitions) const {
    v1::StartChainRequest r;
    r.set_session("s");
    r.add_robots("a");
    r.add_robots("b");
    r.add_behaviors(behavior::PaperBehaviors()[0].name);
    r.add_behaviors(behavior::PaperBehaviors()[1].name);
    r.set_repetitions(repetitions);
    r.set_command_timeout_s(10);
    r.set_offline_timeout_s(20);
    return r;
  }
  // WaitFor: the chain once `done` holds of it (a failure after 60 s).
  template <typename Done>
  v1::Chain WaitFor(Done done, const char* what) {
    v1::Chain last;
    const bool ok = testing::WaitUntil(
        [&] {
          auto c = chains_->Get("s");
          if (c.ok()) last = *c;
          return c.ok() && done(last);
        },
        std::chrono::seconds(60));
    EXPECT_TRUE(ok) << "the chain never got " << what << "; last: " << last.ShortDebugString();
    return last;
  }
  static bool Ended(const v1::Chain& c) {
    return c.state() == v1::CHAIN_STATE_DONE || c.state() == v1::CHAIN_STATE_FAILED ||
           c.state() == v1::CHAIN_STATE_STOPPED;
  }
  // Stored: the sequences of the session's log, in order.
  std::vector<v1::JointSequence> Stored() const {
    std::vector<v1::JointSequence> out;
    EXPECT_TRUE(store_
                    ->ReadLog(session_->id(), 0,
                              [&](const LogRecord& r) {
                                if (r.sequence)
                                  out.emplace_back().ParseFromString(r.sequence->payload);
                                return absl::OkStatus();
                              })
                    .ok());
    return out;
  }

  std::unique_ptr<Sessions> sessions_;
  std::shared_ptr<Session> session_;
  RobotRegistry robots_;
  std::unique_ptr<Chains> chains_;
  std::unique_ptr<InProcessRobot> a_, b_;
};

// Repetition r has teacher robots[(r-1) % n] and student robots[r % n]; the student's
// observation becomes its plan, so each robot's error adds up along the chain: repetition r's
// observations are off the template by the sum of the students' errors so far.
TEST_F(ChainTest, EachStudentsObservationIsTheNextTeachersPlanAndTheErrorAddsUp) {
  const auto started = chains_->Start(Request(3));
  ASSERT_TRUE(started.ok()) << started.status();
  const v1::Chain chain = WaitFor(Ended, "to an end");
  ASSERT_EQ(chain.state(), v1::CHAIN_STATE_DONE) << chain.message();
  ASSERT_EQ(chain.done_size(), 3);
  const double expected_error[] = {2, 3, 5};  // b sees (+2), then a (+1), then b (+2)
  for (int r = 0; r < 3; ++r) {
    const v1::RepetitionSummary& d = chain.done(r);
    EXPECT_EQ(d.repetition(), r + 1);
    EXPECT_EQ(d.teacher(), r % 2 == 0 ? "a" : "b");
    EXPECT_EQ(d.student(), r % 2 == 0 ? "b" : "a");
    EXPECT_NEAR(d.mean_abs_error_deg(), expected_error[r], 1e-9) << "repetition " << r + 1;
    EXPECT_NEAR(d.max_abs_error_deg(), expected_error[r], 1e-9) << "repetition " << r + 1;
  }
  // a performed the templates (rep 1) and then what it observed (rep 3); b what it observed.
  const std::vector<v1::JointSequence> by_a = a_->performed(), by_b = b_->performed();
  ASSERT_EQ(by_a.size(), 4u);
  ASSERT_EQ(by_b.size(), 2u);
  const auto& curl = behavior::PaperBehaviors()[0];
  EXPECT_DOUBLE_EQ(by_a[0].frames(3).positions_deg(0), curl.theta2[3]);
  EXPECT_DOUBLE_EQ(by_b[0].frames(3).positions_deg(0), curl.theta2[3] + 2);
  EXPECT_DOUBLE_EQ(by_a[2].frames(3).positions_deg(0), curl.theta2[3] + 3);
  // Every observation trained once, labelled, one iteration ended per repetition.
  const std::vector<v1::JointSequence> stored = Stored();
  ASSERT_EQ(stored.size(), 6u);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    EXPECT_EQ(stored[i].label(), behavior::PaperBehaviors()[i % 2].name) << i;
    EXPECT_EQ(stored[i].robot_id(), (i / 2) % 2 == 0 ? "b" : "a") << i;
  }
  EXPECT_EQ(session_->snapshot()->iterations_ended, 3);
}

TEST_F(ChainTest, ARobotThatDropsItsLinkPausesTheChainUntilItIsBack) {
  a_->DropLinkAtPerform(2);
  ASSERT_TRUE(chains_->Start(Request(2)).ok());
  const v1::Chain paused = WaitFor(
      [](const v1::Chain& c) { return c.state() == v1::CHAIN_STATE_PAUSED || Ended(c); }, "paused");
  ASSERT_EQ(paused.state(), v1::CHAIN_STATE_PAUSED) << paused.message();
  EXPECT_EQ(paused.message(), "paused: robot a is offline; waiting for it");
  ASSERT_TRUE(a_->dropped());
  a_->Connect();
  const v1::Chain chain = WaitFor(Ended, "to an end");
  EXPECT_EQ(chain.state(), v1::CHAIN_STATE_DONE) << chain.message();
  // The dropped Perform was sent again: a performed behaviour 2 twice.
  const auto by_a = a_->performed();
  ASSERT_EQ(by_a.size(), 3u);
  EXPECT_EQ(by_a[1].ShortDebugString(), by_a[2].ShortDebugString());
  EXPECT_EQ(Stored().size(), 4u);
}

TEST_F(ChainTest, StopEndsTheChainAndRecordsIt) {
  a_->DropLinkAtPerform(1);  // the chain waits for a from its first command on
  ASSERT_TRUE(chains_->Start(Request(5)).ok());
  WaitFor([](const v1::Chain& c) { return c.state() == v1::CHAIN_STATE_PAUSED; }, "paused");
  const auto stopped = chains_->Stop("s");
  ASSERT_TRUE(stopped.ok()) << stopped.status();
  EXPECT_EQ(stopped->state(), v1::CHAIN_STATE_STOPPED);
  // The record says so too: another Chains over the same store reads it.
  Chains other(*sessions_, *store_, robots_);
  const auto recorded = other.Get("s");
  ASSERT_TRUE(recorded.ok()) << recorded.status();
  EXPECT_EQ(recorded->state(), v1::CHAIN_STATE_STOPPED);
  EXPECT_EQ(other.ResumeAll(), 0);
}

// A server that stops mid-chain leaves the record running; the next one resumes it from the
// session's log and asks for no behaviour twice.
TEST_F(ChainTest, AStoppedServerResumesTheChainWhereTheLogSaysItWas) {
  b_->DropLinkAtPerform(1);  // b teaches repetition 2: the first server stops there
  ASSERT_TRUE(chains_->Start(Request(3)).ok());
  WaitFor([](const v1::Chain& c) { return c.state() == v1::CHAIN_STATE_PAUSED; }, "paused");
  chains_->StopAll();
  chains_ = std::make_unique<Chains>(*sessions_, *store_, robots_);
  b_->Connect();
  EXPECT_EQ(chains_->ResumeAll(), 1);
  const v1::Chain chain = WaitFor(Ended, "to an end");
  ASSERT_EQ(chain.state(), v1::CHAIN_STATE_DONE) << chain.message();
  ASSERT_EQ(chain.done_size(), 3);
  EXPECT_NEAR(chain.done(0).mean_abs_error_deg(), 2, 1e-9);  // recomputed from the log
  EXPECT_NEAR(chain.done(1).mean_abs_error_deg(), 3, 1e-9);  // b's plans rebuilt from the log
  EXPECT_NEAR(chain.done(2).mean_abs_error_deg(), 5, 1e-9);
  EXPECT_EQ(Stored().size(), 6u);
}

TEST_F(ChainTest, StartRefusesWhatCannotRun) {
  struct Case {
    const char* what;
    std::function<void(v1::StartChainRequest&)> change;
    absl::StatusCode code;
    std::string message;
  };
  std::vector<std::string> catalog;
  for (const auto& b : behavior::PaperBehaviors()) catalog.push_back(b.name);
  const std::vector<Case> cases = {
      {"an unknown behaviour", [](auto& r) { r.add_behaviors("dance"); },
       absl::StatusCode::kInvalidArgument,
       "behaviors[2] 'dance' is not in the catalog (" + absl::StrJoin(catalog, ", ") + ")"},
      {"too many repetitions", [](auto& r) { r.set_repetitions(10001); },
       absl::StatusCode::kInvalidArgument, "repetitions is 10001; 1 to 10000 (0 = 20)"},
      {"a negative pace", [](auto& r) { r.set_frames_per_second(-1); },
       absl::StatusCode::kInvalidArgument, "frames_per_second: 0 (= 5) to 1000"},
      {"no robots", [](auto& r) { r.clear_robots(); }, absl::StatusCode::kInvalidArgument,
       "robots: at least one robot"},
      {"a robot not connected", [](auto& r) { r.add_robots("c"); },
       absl::StatusCode::kFailedPrecondition,
       "robot 'c' is not connected (connected to session 's': a, b)"},
      {"an unknown session", [](auto& r) { r.set_session("t"); }, absl::StatusCode::kNotFound, ""},
      {"damage to a joint the robot lacks",
       [](auto& r) {
         v1::DamageSpec* d = r.add_damage();
         d->set_robot_id("a");
         d->set_joint("theta9");
         d->set_repetition(1);
       },
       absl::StatusCode::kInvalidArgument,
       "damage[0]: robot 'a' has no joint 'theta9' (its joints: theta2, theta3)"},
  };
  for (const Case& c : cases) {
    v1::StartChainRequest r = Request(1);
    c.change(r);
    const auto started = chains_->Start(r);
    ASSERT_FALSE(started.ok()) << c.what;
    EXPECT_EQ(started.status().code(), c.code) << c.what << ": " << started.status();
    if (c.code != absl::StatusCode::kNotFound) {
      EXPECT_EQ(started.status().message(), c.message) << c.what;
    }
  }
  EXPECT_EQ(chains_->Get("s").status().code(), absl::StatusCode::kNotFound);
  // One chain per session at a time.
  a_->DropLinkAtPerform(1);
  ASSERT_TRUE(chains_->Start(Request(1)).ok());
  EXPECT_EQ(chains_->Start(Request(1)).status().code(), absl::StatusCode::kAlreadyExists);
}

}  // namespace
}  // namespace oldex::server
