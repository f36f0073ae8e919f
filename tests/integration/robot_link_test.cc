// RobotLink against the real oldex-server: the hello is checked, observations are trained once
// and acknowledged, a refused one is acknowledged with its reason, and robotd's link client
// survives the server being killed (-9) and restarted mid-stream with nothing lost and nothing
// trained twice; a robot over its session's rate is slowed, not failed; the load generator's
// robots are acknowledged and stored once.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <numeric>
#include <thread>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "oldex/v1/robot_link.grpc.pb.h"
#include "robotd/link/link_client.h"
#include "tests/testing/channel.h"
#include "tests/testing/run_command.h"
#include "tests/testing/server_process.h"

namespace oldex {
namespace {

using testing::ServerProcess;

class RobotLink : public testing::ScratchDir {
 protected:
  void Start(const std::string& listen = "127.0.0.1:0", std::vector<std::string> flags = {}) {
    server_.reset();
    flags.insert(flags.begin(), {"--data-dir", (dir_ / "var").string()});
    server_ =
        std::make_unique<ServerProcess>(OLDEX_SERVER, flags, std::chrono::seconds(30), listen);
    ASSERT_TRUE(server_->started()) << server_->log();
    channel_ = testing::TestChannel(server_->address());
  }
  void Create(const std::string& name, std::vector<std::string> joints = {}) {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name(name);
    for (auto& j : joints) req.mutable_config()->add_joint_names(j);
    v1::Session s;
    ASSERT_TRUE(v1::Learner::NewStub(channel_)->CreateSession(&ctx, req, &s).ok());
  }
  std::uint64_t Sequences(const std::string& name) {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session(name);
    v1::Session s;
    EXPECT_TRUE(v1::Admin::NewStub(channel_)->GetSession(&ctx, req, &s).ok());
    return s.sequences();
  }
  static v1::RobotMessage Hello(const std::string& robot, const std::string& session) {
    v1::RobotMessage m;
    m.mutable_hello()->set_robot_id(robot);
    m.mutable_hello()->set_session(session);
    return m;
  }
  // Opens a raw Connect stream and returns how the server ends it after `first`.
  grpc::Status Refusal(const v1::RobotMessage& first) {
    grpc::ClientContext ctx;
    auto stream = v1::RobotLink::NewStub(channel_)->Connect(&ctx);
    stream->Write(first);
    stream->WritesDone();
    v1::ServerCommand c;
    while (stream->Read(&c)) {
    }
    return stream->Finish();
  }

  std::unique_ptr<ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

std::vector<v1::JointSequence> Observations(int n) {
  std::vector<v1::JointSequence> out;
  for (const auto& s : experiments::Simulate({.seed = 5, .repetitions = 4})) {
    if (static_cast<int>(out.size()) == n) break;
    v1::JointSequence m = api::ToProto(s.sequence);
    m.clear_robot_id();
    m.clear_sequence_id();
    out.push_back(std::move(m));
  }
  return out;
}

TEST_F(RobotLink, TheHelloIsChecked) {
  Start();
  Create("s");
  v1::RobotMessage observation;
  *observation.mutable_observation() = Observations(1)[0];
  EXPECT_EQ(Refusal(observation).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Refusal(Hello("r1", "nope")).error_code(), grpc::StatusCode::NOT_FOUND);
  const grpc::Status bad = Refusal(Hello("r 1", "s"));
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("robot id"), std::string::npos) << bad.error_message();
  EXPECT_EQ(Refusal(Hello("", "s")).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(RobotLink, RefusedObservationsAreAcknowledgedWithTheReason) {
  Start();
  Create("fixed", {"theta2", "theta3"});
  grpc::ClientContext ctx;
  auto stream = v1::RobotLink::NewStub(channel_)->Connect(&ctx);
  ASSERT_TRUE(stream->Write(Hello("r1", "fixed")));
  v1::ServerCommand c;
  ASSERT_TRUE(stream->Read(&c));
  ASSERT_TRUE(c.has_welcome());
  EXPECT_EQ(c.welcome().last_sequence_id(), 0u);
  v1::RobotMessage m;
  *m.mutable_observation() = Observations(1)[0];
  m.mutable_observation()->set_sequence_id(1);
  m.mutable_observation()->set_joint_names(1, "knee");
  ASSERT_TRUE(stream->Write(m));
  ASSERT_TRUE(stream->Read(&c));
  ASSERT_TRUE(c.has_ack());
  EXPECT_EQ(c.ack().sequence_id(), 1u);
  EXPECT_NE(c.ack().rejected().find("'knee' is not one of the session's joints"), std::string::npos)
      << c.ack().rejected();
  m.mutable_observation()->set_joint_names(1, "theta3");
  m.mutable_observation()->set_robot_id("someone-else");
  ASSERT_TRUE(stream->Write(m));
  ASSERT_TRUE(stream->Read(&c));
  EXPECT_NE(c.ack().rejected().find("not this connection's robot"), std::string::npos);
  m.mutable_observation()->clear_robot_id();
  ASSERT_TRUE(stream->Write(m));
  ASSERT_TRUE(stream->Read(&c));
  EXPECT_EQ(c.ack().rejected(), "");
  EXPECT_EQ(Sequences("fixed"), 1u);  // only the good one
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

// The stream is not read while the session is over its rate (the handler does not block a
// thread either: the link's job comes back when the rate allows), so a robot that sends 40
// observations at once gets them acknowledged at 10/s after the burst of 11, every one of them.
TEST_F(RobotLink, ObservationsOverTheSessionsRateAreSlowedNotFailed) {
  Start("127.0.0.1:0", {"--session-rate", "10"});
  Create("paced");
  grpc::ClientContext ctx;
  auto stream = v1::RobotLink::NewStub(channel_)->Connect(&ctx);
  ASSERT_TRUE(stream->Write(Hello("r1", "paced")));
  v1::ServerCommand c;
  ASSERT_TRUE(stream->Read(&c));
  ASSERT_TRUE(c.has_welcome());
  constexpr int kObservations = 40;
  const auto observations = Observations(kObservations);
  ASSERT_EQ(observations.size(), static_cast<std::size_t>(kObservations));
  const auto start = std::chrono::steady_clock::now();
  std::thread writer([&] {
    for (int i = 0; i < kObservations; ++i) {
      v1::RobotMessage m;
      *m.mutable_observation() = observations[static_cast<std::size_t>(i)];
      m.mutable_observation()->set_sequence_id(static_cast<std::uint64_t>(i + 1));
      if (!stream->Write(m)) break;
    }
  });
  std::vector<std::uint64_t> acked;
  while (acked.size() < static_cast<std::size_t>(kObservations) && stream->Read(&c)) {
    if (!c.has_ack()) {
      ADD_FAILURE() << "not an Ack: " << c.ShortDebugString();
      break;
    }
    EXPECT_EQ(c.ack().rejected(), "");
    acked.push_back(c.ack().sequence_id());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (acked.size() < static_cast<std::size_t>(kObservations)) ctx.TryCancel();  // frees the writer
  writer.join();
  std::vector<std::uint64_t> expected(kObservations);
  std::iota(expected.begin(), expected.end(), 1);
  EXPECT_EQ(acked, expected) << "every observation acknowledged once, in order";
  const double floor = (kObservations - 11) / 10.0;
  EXPECT_GE(seconds, floor * 0.98) << "40 observations at 10/s after a burst of 11";
  EXPECT_EQ(Sequences("paced"), static_cast<std::uint64_t>(kObservations));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

// oldex-loadgen --rpc robotlink, the load behind docs/server.md's RobotLink figures: its robots
// pipeline observations on RobotLink and end iterations, and every acknowledged observation is
// stored once (--verify).
TEST_F(RobotLink, TheLoadGeneratorsRobotsAreAcknowledgedAndStoredOnce) {
  Start();
  const auto run = testing::RunCommand(
      std::string(OLDEX_LOADGEN) + " --rpc robotlink --server " + server_->address() +
      " --streams 3 --duration 1.5 --iteration-size 20 --window 8 --prefix lg --verify 2>&1");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("robotlink: streams 3, connections 3, batch 1, window 8"),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("stream errors 0"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("verify: 3 sessions"), std::string::npos) << run.out;
  for (const char* session : {"lg-0", "lg-1", "lg-2"}) {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session(session);
    v1::Session s;
    ASSERT_TRUE(v1::Admin::NewStub(channel_)->GetSession(&ctx, req, &s).ok()) << session;
    EXPECT_GE(s.sequences(), 20u) << session;
    EXPECT_GE(s.iterations_ended(), 1) << session << ": the robot ends an iteration every 20";
  }
  EXPECT_EQ(
      testing::RunCommand(std::string(OLDEX_LOADGEN) + " --rpc robotlink --batch 5 --server " +
                          server_->address() + " 2>&1")
          .exit_code,
      2)
      << "an observation is one sequence";
}

TEST_F(RobotLink, ALinkSurvivesAServerKilledAndRestartedMidStream) {
  Start();
  Create("arm");
  const std::string address = server_->address();
  robotd::LinkOptions o;
  o.server = address;
  o.hello = Hello("r1", "arm").hello();
  o.initial_backoff = std::chrono::milliseconds(20);
  o.max_backoff = std::chrono::milliseconds(200);
  robotd::LinkClient link(o, [](const v1::ServerCommand&) { return v1::CommandDone{}; });
  link.Start();
  ASSERT_TRUE(link.WaitConnected(std::chrono::seconds(10)));
  const auto observations = Observations(90);
  std::vector<std::uint64_t> tickets;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (i == 30) {
      // Wait for some acknowledgements, then kill the server with more in flight.
      ASSERT_TRUE(link.WaitAcked(tickets[10], std::chrono::seconds(10)).ok());
      server_->Kill(SIGKILL);
    }
    if (i == 60) Start(address);  // back on the same address and store
    auto t = link.Send(observations[i]);
    ASSERT_TRUE(t.ok()) << t.status();
    tickets.push_back(*t);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::set<std::uint64_t> ids;
  for (std::uint64_t t : tickets) {
    if (t <= tickets[10]) continue;  // taken above
    auto id = link.WaitAcked(t, std::chrono::seconds(30));
    ASSERT_TRUE(id.ok()) << id.status();
    ids.insert(*id);
  }
  EXPECT_EQ(ids.size(), 90u - 11u);  // every id distinct
  const robotd::LinkStats st = link.stats();
  EXPECT_EQ(st.unacked, 0u);
  EXPECT_GE(st.connects, 2u);
  EXPECT_EQ(Sequences("arm"), 90u);  // none lost, none trained twice
  link.Stop();

  // A new link for the same robot continues above the stored ids.
  grpc::ClientContext ctx;
  auto stream = v1::RobotLink::NewStub(channel_)->Connect(&ctx);
  ASSERT_TRUE(stream->Write(Hello("r1", "arm")));
  v1::ServerCommand c;
  ASSERT_TRUE(stream->Read(&c));
  EXPECT_EQ(c.welcome().last_sequence_id(), *ids.rbegin());
  ctx.TryCancel();
}

}  // namespace
}  // namespace oldex
