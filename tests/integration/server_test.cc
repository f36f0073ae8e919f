// oldex-server as users run it: the real binary on 127.0.0.1 (port 0), real gRPC, a real
// SQLite file in a scratch data dir; processes started, stopped and killed.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "oldex/v1/robot_link.grpc.pb.h"
#include "server/store/sqlite_store.h"
#include "tests/testing/channel.h"
#include "tests/testing/free_port.h"
#include "tests/testing/old_sqlite_store.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/postgres_cluster.h"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace oldex {
namespace {

using testing::ServerProcess;

const std::vector<std::string> kThree = {"waving", "hail_cab", "cheer"};

using testing::PaperIterations;

class Server : public testing::ScratchDir {
 protected:
  void Start(std::vector<std::string> extra = {}, const std::string& listen = "127.0.0.1:0") {
    std::vector<std::string> args = {"--data-dir", data()};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<ServerProcess>(OLDEX_SERVER, args, std::chrono::seconds(30), listen);
    ASSERT_TRUE(server_->started()) << server_->log();
    channel_ = testing::TestChannel(server_->address());
    learner_ = v1::Learner::NewStub(channel_);
    admin_ = v1::Admin::NewStub(channel_);
  }
  // Stop closes our connection (an open idle client holds a graceful shutdown for seconds
  // while gRPC waits on it) and sends SIGTERM; returns the exit code.
  int Stop() {
    learner_.reset();
    admin_.reset();
    channel_.reset();
    return server_->Stop();
  }
  std::string data() const { return (dir_ / "data").string(); }

  v1::Session Create(const std::string& name, v1::SessionConfig config = {}) {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name(name);
    *req.mutable_config() = config;
    v1::Session s;
    const grpc::Status st = learner_->CreateSession(&ctx, req, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s;
  }
  grpc::Status Train(const v1::TrainRequest& req, v1::TrainResponse* resp = nullptr) {
    grpc::ClientContext ctx;
    v1::TrainResponse r;
    return learner_->Train(&ctx, req, resp ? resp : &r);
  }
  v1::Session Get(const std::string& name) {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session(name);
    v1::Session s;
    EXPECT_TRUE(admin_->GetSession(&ctx, req, &s).ok());
    return s;
  }
  // Trees returns every context's tree, serialised (equal trees encode identically).
  std::vector<std::string> Trees(const std::string& name) {
    std::vector<std::string> out;
    const v1::Session s = Get(name);
    for (std::uint32_t c = 0; c < s.contexts(); ++c) {
      grpc::ClientContext ctx;
      v1::GetTreeRequest req;
      req.set_session(name);
      req.set_context(static_cast<int>(c));
      v1::GetTreeResponse resp;
      EXPECT_TRUE(admin_->GetTree(&ctx, req, &resp).ok());
      out.push_back(resp.tree().SerializeAsString());
    }
    return out;
  }

  // KillNineDuringAStream streams sequences to a server started with `flags`, kills it with
  // SIGKILL half way, and checks after a restart that every acknowledged sequence is stored and
  // that sending everything again trains each sequence exactly once.
  void KillNineDuringAStream(const std::vector<std::string>& flags) {
    Start(flags);
    Create("k");
    const auto data = experiments::Simulate({.seed = 6, .repetitions = 4});
    std::atomic<std::size_t> acked{0};
    {
      grpc::ClientContext ctx;
      auto stream = learner_->StreamTrain(&ctx);
      std::thread reader([&] {
        v1::TrainResponse resp;
        while (stream->Read(&resp)) acked = resp.request_id() + 1;
      });
      for (std::size_t i = 0; i < data.size(); ++i) {
        v1::TrainRequest r;
        r.set_session("k");
        r.set_request_id(i);
        *r.add_sequences() = api::ToProto(data[i].sequence);
        if (!stream->Write(r)) break;
        if (i == data.size() / 2) {
          if (!testing::WaitUntil([&] { return acked >= 10; }, std::chrono::seconds(60))) {
            ADD_FAILURE() << "fewer than 10 acknowledgements in 60 s: " << acked.load();
            break;
          }
          server_->Kill(SIGKILL);
        }
      }
      ctx.TryCancel();
      reader.join();
    }
    ASSERT_GE(acked.load(), 10u);
    Start();
    const std::uint64_t stored = Get("k").sequences();
    EXPECT_GE(stored, acked.load());  // every acknowledged one
    EXPECT_LE(stored, data.size() / 2 + 1);
    // Sending everything again: the stored ones are duplicates, the rest train; nothing twice.
    v1::TrainRequest all;
    all.set_session("k");
    for (const auto& s : data) *all.add_sequences() = api::ToProto(s.sequence);
    v1::TrainResponse resp;
    ASSERT_TRUE(Train(all, &resp).ok());
    EXPECT_EQ(resp.duplicates(), stored);
    EXPECT_EQ(resp.accepted(), data.size() - stored);
    EXPECT_EQ(Get("k").sequences(), data.size());
  }

  std::unique_ptr<ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Learner::Stub> learner_;
  std::unique_ptr<v1::Admin::Stub> admin_;
};

// Starting: the server listens while it loads its sessions; meanwhile health answers
// NOT_SERVING and calls are UNAVAILABLE ("starting"), and once every session is back health
// turns SERVING.  The load is a whole log to replay (no checkpoint: killed -9).
TEST_F(Server, HealthIsNotServingWhileTheSessionsLoadThenServing) {
  Start({"--checkpoint-every", "0"});
  constexpr int kSessions = 30;
  for (int s = 0; s < kSessions; ++s) {
    const std::string name = "load-" + std::to_string(s);
    Create(name);
    for (const auto& r : PaperIterations(name, {.seed = 3})) ASSERT_TRUE(Train(r).ok());
  }
  server_->Kill(SIGKILL);
  learner_.reset();
  admin_.reset();
  channel_.reset();

  const std::string address = "127.0.0.1:" + std::to_string(testing::FreePort());
  // Reconnect quickly: the port opens while we poll (gRPC's default backoff is a second).
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 10);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 10);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 20);
  auto channel = testing::TestChannel(address, args);
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto learner = v1::Learner::NewStub(channel);
  std::atomic<bool> started{false};
  std::thread start([&] {
    Start({"--checkpoint-every", "0"}, address);
    started = true;
  });
  int not_serving = 0;
  grpc::Status refused;
  while (!started) {
    grpc::ClientContext ctx;
    ctx.set_wait_for_ready(true);  // until the port is open
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
    grpc::health::v1::HealthCheckRequest req;
    req.set_service("oldex.v1.Learner");
    grpc::health::v1::HealthCheckResponse resp;
    if (health->Check(&ctx, req, &resp).ok() &&
        resp.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING && !started) {
      if (++not_serving == 1) {
        grpc::ClientContext tctx;
        v1::TrainResponse tresp;
        refused = learner->Train(&tctx, PaperIterations("load-0", {.seed = 3}).front(), &tresp);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  start.join();
  ASSERT_TRUE(server_ && server_->started());
  EXPECT_GT(not_serving, 0) << "health never answered NOT_SERVING while loading: "
                            << server_->log();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.error_message();
  EXPECT_NE(refused.error_message().find("starting"), std::string::npos) << refused.error_message();
  grpc::ClientContext ctx;
  ctx.set_wait_for_ready(true);
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(health->Check(&ctx, req, &resp).ok());
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Get("load-0").sequences(), 900u);  // the refused request stored nothing
  EXPECT_EQ(Get("load-" + std::to_string(kSessions - 1)).sequences(), 900u);
}

// Draining: on SIGTERM health turns NOT_SERVING at once (load balancers stop sending), while
// the calls in flight may still finish; then the server exits 0.
TEST_F(Server, HealthTurnsNotServingWhenDraining) {
  Start({"--drain-seconds", "2"});
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext ctx;
  grpc::health::v1::HealthCheckRequest req;
  req.set_service("oldex.v1.Learner");
  auto watch = health->Watch(&ctx, req);
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  server_->Signal(SIGTERM);
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  ctx.TryCancel();
  watch->Finish();
  channel_.reset();
  EXPECT_EQ(server_->Stop(), 0) << server_->log();
}

TEST_F(Server, ServesHealthAndReflectionListsItsServices) {
  Start();
  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (const char* service : {"", "oldex.v1.Learner", "oldex.v1.Admin", "oldex.v1.RobotLink"}) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    ASSERT_TRUE(health->Check(&ctx, req, &resp).ok()) << service;
    EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
  auto reflection = grpc::reflection::v1alpha::ServerReflection::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = reflection->ServerReflectionInfo(&ctx);
  grpc::reflection::v1alpha::ServerReflectionRequest req;
  req.set_list_services("");
  ASSERT_TRUE(stream->Write(req));
  grpc::reflection::v1alpha::ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::set<std::string> names;
  for (const auto& s : resp.list_services_response().service()) names.insert(s.name());
  for (const char* s :
       {"oldex.v1.Learner", "oldex.v1.Admin", "oldex.v1.RobotLink", "grpc.health.v1.Health"}) {
    EXPECT_TRUE(names.count(s)) << s;
  }
  stream->WritesDone();
}

TEST_F(Server, LearnsThePapersBehavioursAndClassifiesWithScoresAndPath) {
  Start();
  Create("arm");
  std::vector<v1::ContextEvent> events;
  for (const v1::TrainRequest& r : PaperIterations("arm", {.seed = 3, .behaviors = kThree})) {
    v1::TrainResponse resp;
    ASSERT_TRUE(Train(r, &resp).ok());
    EXPECT_EQ(resp.request_id(), r.request_id());
    EXPECT_EQ(resp.accepted(), static_cast<std::uint32_t>(r.sequences_size()));
    EXPECT_EQ(resp.iterations_ended(), r.end_iteration());
    events.insert(events.end(), resp.events().begin(), resp.events().end());
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].kind(), v1::EVENT_KIND_START);
  EXPECT_EQ(events[0].iteration(), 1);
  const v1::Session s = Get("arm");
  EXPECT_EQ(s.iterations_ended(), 20);
  EXPECT_EQ(s.sequences(), 20u * 3 * 5);
  // Test data from the last repetitions of an independent run, classified by the current
  // context: the right behaviour, leaf counts as scores, a path of tests.
  int right = 0, n = 0;
  for (const auto& t : experiments::Simulate({.seed = 99, .behaviors = kThree})) {
    if (t.sequence.iteration < 18) continue;
    grpc::ClientContext ctx;
    v1::ClassifyRequest req;
    req.set_session("arm");
    *req.mutable_sequence() = api::ToProto(t.sequence);
    req.mutable_sequence()->clear_label();
    v1::ClassifyResponse resp;
    ASSERT_TRUE(learner_->Classify(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.context(), s.current_context());
    EXPECT_EQ(resp.scores_size(), 3);
    double total = 0;
    for (const auto& sc : resp.scores()) total += sc.probability();
    EXPECT_NEAR(total, 1.0, 1e-9);
    EXPECT_FALSE(resp.path().empty());
    right += resp.label() == t.sequence.label;
    ++n;
  }
  EXPECT_GE(right, n * 9 / 10) << right << " of " << n;
  // A context and a choice together, or a choice that does not exist, are refused by name.
  const auto one = experiments::Simulate({.seed = 99, .repetitions = 1, .behaviors = kThree});
  for (const auto& [context, choice, says] : std::vector<std::tuple<int, int, std::string>>{
           {0, v1::CONTEXT_CHOICE_BEST,
            "context (0) and choice (CONTEXT_CHOICE_BEST) are exclusive"},
           {-1, 99, "choice 99 is not a ContextChoice"}}) {
    grpc::ClientContext ctx;
    v1::ClassifyRequest req;
    req.set_session("arm");
    *req.mutable_sequence() = api::ToProto(one.front().sequence);
    if (context >= 0) req.set_context(context);
    req.set_choice(static_cast<v1::ContextChoice>(choice));
    v1::ClassifyResponse resp;
    const grpc::Status st = learner_->Classify(&ctx, req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << says;
    EXPECT_NE(st.error_message().find(says), std::string::npos) << st.error_message();
  }
}

TEST_F(Server, StreamTrainAcknowledgesEachRequestInOrderWithItsEvents) {
  Start();
  Create("s");
  grpc::ClientContext ctx;
  auto stream = learner_->StreamTrain(&ctx);
  const auto reqs = PaperIterations("s", {.seed = 4, .repetitions = 6, .behaviors = kThree});
  for (const auto& r : reqs) ASSERT_TRUE(stream->Write(r));
  stream->WritesDone();
  v1::TrainResponse resp;
  std::uint64_t expect = 0;
  while (stream->Read(&resp)) {
    EXPECT_EQ(resp.request_id(), expect++);
    if (resp.request_id() == 0) {
      ASSERT_EQ(resp.events_size(), 1);
      EXPECT_EQ(resp.events(0).kind(), v1::EVENT_KIND_START);
    }
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(expect, reqs.size());
}

TEST_F(Server, ABadRequestEndsTheStreamWithItsCodeAndEarlierOnesStay) {
  Start();
  Create("b");
  grpc::ClientContext ctx;
  auto stream = learner_->StreamTrain(&ctx);
  auto reqs = PaperIterations("b", {.seed = 4, .repetitions = 4, .behaviors = kThree});
  reqs[2].mutable_sequences(0)->mutable_frames(0)->set_positions_deg(0, std::nan(""));
  for (const auto& r : reqs) stream->Write(r);
  stream->WritesDone();
  v1::TrainResponse resp;
  int acks = 0;
  while (stream->Read(&resp)) ++acks;
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_NE(st.error_message().find("sequences[0]: frames[0].positions_deg[0]"), std::string::npos)
      << st.error_message();
  EXPECT_EQ(acks, 2);
  EXPECT_EQ(Get("b").iterations_ended(), 2);
  EXPECT_EQ(Get("b").sequences(), 2u * 3 * 5);
}

// A stopping server ends an open training stream at once with UNAVAILABLE (it would hold the
// drain to its deadline otherwise): what was acknowledged is stored, and the client sends the
// rest again to the next server.
TEST_F(Server, SigtermEndsAnOpenStreamWithUnavailableKeepingWhatWasAcknowledged) {
  Start({"--drain-seconds", "20"});
  Create("t");
  const auto reqs = PaperIterations("t", {.seed = 4, .repetitions = 4, .behaviors = kThree});
  grpc::ClientContext ctx;
  auto stream = learner_->StreamTrain(&ctx);
  v1::TrainResponse resp;
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(stream->Write(reqs[i]));
    ASSERT_TRUE(stream->Read(&resp));
    EXPECT_EQ(resp.request_id(), reqs[i].request_id());
  }
  const auto signalled = std::chrono::steady_clock::now();
  server_->Signal(SIGTERM);
  while (stream->Read(&resp)) {
  }
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_NE(st.error_message().find("stopping"), std::string::npos) << st.error_message();
  EXPECT_LT(std::chrono::steady_clock::now() - signalled, std::chrono::seconds(10));
  EXPECT_EQ(Stop(), 0) << server_->log();
  Start();
  EXPECT_EQ(Get("t").sequences(),
            static_cast<std::uint64_t>(reqs[0].sequences_size() + reqs[1].sequences_size()));
  EXPECT_EQ(Get("t").iterations_ended(), 2);
}

TEST_F(Server, WatchersSeePastAndLiveEvents) {
  Start();
  Create("w");
  const auto reqs = PaperIterations(
      "w", {.seed = 12, .break_at = 3, .broken = experiments::Broken::kBoth, .behaviors = kThree});
  ASSERT_TRUE(Train(reqs[0]).ok());  // START, before anyone watches
  grpc::ClientContext ctx;
  v1::WatchEventsRequest req;
  req.set_session("w");
  req.set_follow(true);
  auto watch = admin_->WatchEvents(&ctx, req);
  for (std::size_t i = 1; i < 5; ++i) ASSERT_TRUE(Train(reqs[i]).ok());  // elbow lost at 3
  v1::SessionEvent e;
  ASSERT_TRUE(watch->Read(&e));
  EXPECT_EQ(e.context().kind(), v1::EVENT_KIND_START);
  ASSERT_TRUE(watch->Read(&e));
  EXPECT_EQ(e.context().kind(), v1::EVENT_KIND_CONFIGURATION);
  EXPECT_EQ(e.context().iteration(), 4);  // repetition 3 is iteration 4
  EXPECT_EQ(e.context().removed_attributes_size(), 15);
  ctx.TryCancel();
  // Without follow, the past events and then the end of the stream.
  grpc::ClientContext past;
  req.set_follow(false);
  auto once = admin_->WatchEvents(&past, req);
  int n = 0;
  while (once->Read(&e)) ++n;
  EXPECT_TRUE(once->Finish().ok());
  EXPECT_EQ(n, 2);
}

TEST_F(Server, RestartRebuildsIdenticalTrees) {
  Start();
  Create("arm");
  for (const auto& r :
       PaperIterations("arm", {.seed = 5, .break_at = 10, .broken = experiments::Broken::kOne})) {
    ASSERT_TRUE(Train(r).ok());
  }
  const std::vector<std::string> before = Trees("arm");
  const v1::Session s = Get("arm");
  ASSERT_GE(before.size(), 2u);  // the breakdown opened a configuration context
  EXPECT_EQ(Stop(), 0) << server_->log();
  Start();
  EXPECT_EQ(Trees("arm"), before);
  const v1::Session again = Get("arm");
  EXPECT_EQ(again.sequences(), s.sequences());
  EXPECT_EQ(again.iterations_ended(), s.iterations_ended());
  EXPECT_EQ(again.current_context(), s.current_context());
}

// Checkpoints (docs/server.md): after kill -9 the server restores each session's last
// checkpoint and replays only the log after it; training then goes on exactly as in a session
// that was never interrupted.  A damaged checkpoint is ignored (logged), the whole log is
// replayed, and nothing changes either.
TEST_F(Server, CheckpointsGiveTheTreesOfAnUninterruptedSessionAfterKillNine) {
  const auto arm =
      PaperIterations("arm", {.seed = 8, .break_at = 10, .broken = experiments::Broken::kOne});
  auto ref =
      PaperIterations("ref", {.seed = 8, .break_at = 10, .broken = experiments::Broken::kOne});
  ASSERT_EQ(arm.size(), 20u);
  Start({"--checkpoint-every", "100"});  // a repetition is 45 sequences
  Create("arm");
  Create("ref");
  for (std::size_t i = 0; i < 13; ++i) ASSERT_TRUE(Train(arm[i]).ok());
  // The last checkpoint before the kill: at S sequences and I iterations (a debug line;
  // ServerProcess runs the server with --log-level debug).
  const std::string before = server_->log();
  const std::string mark = "session 'arm': checkpoint of ";
  const std::size_t last = before.rfind(mark);
  ASSERT_NE(last, std::string::npos) << before;
  ASSERT_NE(before.find(" at ", last), std::string::npos) << before.substr(last, 120);
  int checkpoint_sequences = 0, checkpoint_iterations = 0;
  ASSERT_EQ(
      std::sscanf(before.c_str() + before.find(" at ", last), " at %d sequences, %d iterations",
                  &checkpoint_sequences, &checkpoint_iterations),
      2)
      << before.substr(last, 120);
  server_->Kill(SIGKILL);
  Start();
  const std::string restart = server_->log();
  EXPECT_NE(restart.find("session 'arm': 585 sequences, 13 iterations"), std::string::npos)
      << restart;
  // Exactly the log after that checkpoint was replayed: one record per sequence and one per
  // iteration end.
  const int replayed_expected = (585 - checkpoint_sequences) + (13 - checkpoint_iterations);
  EXPECT_GT(checkpoint_sequences, 0);
  EXPECT_NE(restart.find(absl::StrCat("(from its checkpoint, ", replayed_expected,
                                      " log records replayed)")),
            std::string::npos)
      << "expected " << replayed_expected << " records after the checkpoint at "
      << checkpoint_sequences << " sequences: " << restart;
  for (std::size_t i = 13; i < arm.size(); ++i) ASSERT_TRUE(Train(arm[i]).ok());
  for (const auto& r : ref) ASSERT_TRUE(Train(r).ok());
  const std::vector<std::string> trees = Trees("ref");
  ASSERT_GE(trees.size(), 3u);
  EXPECT_EQ(Trees("arm"), trees);

  // A clean stop checkpoints every session; damage arm's, and the whole log is replayed.
  ASSERT_EQ(Stop(), 0) << server_->log();
  EXPECT_NE(server_->log().find("sessions checkpointed"), std::string::npos);
  {
    sqlite3* db;
    ASSERT_EQ(sqlite3_open((dir_ / "data" / "oldex.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "UPDATE checkpoints SET payload = x'0a05ffffffffff' WHERE session_id ="
                           " (SELECT id FROM sessions WHERE name = 'arm')",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    EXPECT_EQ(sqlite3_changes(db), 1);
    sqlite3_close(db);
  }
  Start();
  const std::string damaged = server_->log();
  EXPECT_NE(damaged.find("session 'arm': checkpoint at log position"), std::string::npos)
      << damaged;
  EXPECT_NE(damaged.find("session 'arm': 900 sequences, 20 iterations"), std::string::npos)
      << damaged;
  EXPECT_NE(damaged.find("(from its checkpoint, 0 log records replayed)"), std::string::npos)
      << damaged;  // ref's
  EXPECT_EQ(Trees("arm"), trees);
  EXPECT_EQ(Trees("ref"), trees);
}

// The same server on PostgreSQL (--store): training, kill -9, restart from the database alone
// (the data dir is not used), and the trees of an uninterrupted session.  Restarted at the same
// address, the server takes its sessions' leases back at once.
TEST_F(Server, RunsOnPostgreSQLAndSurvivesKillNine) {
  auto& pg = testing::PostgresCluster::Shared();
  ASSERT_TRUE(pg.ok()) << pg.error();
  pg.CreateDatabase("server_pg");
  const std::vector<std::string> store = {"--store", pg.uri("server_pg"), "--checkpoint-every",
                                          "100"};
  const auto arm =
      PaperIterations("arm", {.seed = 9, .break_at = 10, .broken = experiments::Broken::kOne});
  const auto ref =
      PaperIterations("ref", {.seed = 9, .break_at = 10, .broken = experiments::Broken::kOne});
  const std::string listen = "127.0.0.1:" + std::to_string(testing::FreePort());
  Start(store, listen);
  EXPECT_NE(server_->log().find("sessions loaded from PostgreSQL"), std::string::npos)
      << server_->log();
  Create("arm");
  Create("ref");
  for (std::size_t i = 0; i < 11; ++i) ASSERT_TRUE(Train(arm[i]).ok());
  server_->Kill(SIGKILL);
  std::filesystem::remove_all(data());
  Start(store, listen);
  EXPECT_EQ(Get("arm").sequences(), 11u * 45u);
  for (std::size_t i = 11; i < arm.size(); ++i) ASSERT_TRUE(Train(arm[i]).ok());
  for (const auto& r : ref) ASSERT_TRUE(Train(r).ok());
  const std::vector<std::string> trees = Trees("ref");
  ASSERT_GE(trees.size(), 3u);
  EXPECT_EQ(Trees("arm"), trees);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "data" / "oldex.db"));
}

// A client that cancels its stream with requests still training and acknowledgements unread
// leaves its session whole (what was acknowledged is stored, nothing half; the training job in
// hand finishes, unacknowledged) and the server serving; sending everything again stores each
// sequence once.
TEST_F(Server, ACancelledStreamLeavesItsSessionWholeAndTheServerServing) {
  Start();
  Create("c");
  const auto data = experiments::Simulate({.seed = 6, .repetitions = 4});
  std::vector<v1::TrainRequest> reqs;
  for (std::size_t i = 0; i < data.size(); ++i) {
    v1::TrainRequest& r = reqs.emplace_back();
    r.set_session("c");
    r.set_request_id(i);
    *r.add_sequences() = api::ToProto(data[i].sequence);
    if ((i + 1) % 45 == 0) r.set_end_iteration(static_cast<int>((i + 1) / 45));
  }
  std::size_t acked = 0;
  {
    grpc::ClientContext ctx;
    auto stream = learner_->StreamTrain(&ctx);
    for (const auto& r : reqs) ASSERT_TRUE(stream->Write(r));
    v1::TrainResponse resp;
    while (acked < 20 && stream->Read(&resp)) ++acked;
    ctx.TryCancel();
    while (stream->Read(&resp)) ++acked;
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  ASSERT_GE(acked, 20u);
  const std::uint64_t stored = Get("c").sequences();
  EXPECT_GE(stored, acked);
  EXPECT_LE(stored, reqs.size());
  // Everything again, on a new stream: the stored ones are duplicates, the rest train.
  grpc::ClientContext ctx;
  auto stream = learner_->StreamTrain(&ctx);
  for (const auto& r : reqs) ASSERT_TRUE(stream->Write(r));
  stream->WritesDone();
  v1::TrainResponse resp;
  std::uint64_t accepted = 0, duplicates = 0;
  std::size_t answers = 0;
  while (stream->Read(&resp)) {
    accepted += resp.accepted();
    duplicates += resp.duplicates();
    ++answers;
  }
  ASSERT_TRUE(stream->Finish().ok());
  EXPECT_EQ(answers, reqs.size());
  // The job in hand when the cancel came may still have stored a few after `stored` was read.
  EXPECT_GE(duplicates, stored);
  EXPECT_EQ(accepted + duplicates, reqs.size());
  EXPECT_EQ(Get("c").sequences(), reqs.size());
  EXPECT_EQ(Get("c").iterations_ended(), static_cast<int>(reqs.size() / 45));
}

TEST_F(Server, EveryAcknowledgedSequenceSurvivesKillNine) { KillNineDuringAStream({}); }

// The same with a commit window: an acknowledgement still means committed.
TEST_F(Server, EveryAcknowledgedSequenceSurvivesKillNineUnderACommitWindow) {
  KillNineDuringAStream({"--commit-window-ms", "20"});
}

TEST_F(Server, ResentSequencesAndIterationEndsAreAcknowledgedAndAppliedOnce) {
  Start();
  Create("d");
  const auto reqs = PaperIterations("d", {.seed = 7, .repetitions = 3, .behaviors = kThree});
  for (const auto& r : reqs) ASSERT_TRUE(Train(r).ok());
  const auto trees = Trees("d");
  v1::TrainResponse resp;
  ASSERT_TRUE(Train(reqs[1], &resp).ok());  // a retry of iteration 2
  EXPECT_EQ(resp.accepted(), 0u);
  EXPECT_EQ(resp.duplicates(), static_cast<std::uint32_t>(reqs[1].sequences_size()));
  EXPECT_EQ(resp.iterations_ended(), 3);
  EXPECT_EQ(Trees("d"), trees);
  EXPECT_EQ(Get("d").sequences(), 3u * 3 * 5);
}

// --commit-window-ms: each acknowledgement waits for its commit's window, and what was
// acknowledged is stored (a restart without the window has it all, and the same trees).
TEST_F(Server, ACommitWindowDelaysEachAcknowledgementAndStoresEverything) {
  const auto window = std::chrono::milliseconds(250);
  Start({"--commit-window-ms", std::to_string(window.count())});
  Create("w");
  const auto reqs = PaperIterations("w", {.seed = 7, .repetitions = 2, .behaviors = kThree});
  for (const auto& r : reqs) {
    const auto t0 = std::chrono::steady_clock::now();
    v1::TrainResponse resp;
    ASSERT_TRUE(Train(r, &resp).ok());
    EXPECT_GE(std::chrono::steady_clock::now() - t0, window);
    EXPECT_EQ(resp.accepted(), static_cast<std::uint32_t>(r.sequences_size()));
  }
  const auto trees = Trees("w");
  ASSERT_EQ(Stop(), 0);
  Start();
  EXPECT_EQ(Get("w").sequences(), 2u * 3 * 5);
  EXPECT_EQ(Trees("w"), trees);
}

// A table of malformed requests, each with the code and a word of the message it must get;
// afterwards the session is exactly as it was.
TEST_F(Server, MalformedRequestsGetTheirCodeAndChangeNothing) {
  Start();
  v1::SessionConfig fixed;
  fixed.add_joint_names("theta2");
  fixed.add_joint_names("theta3");
  Create("m", fixed);
  const auto reqs = PaperIterations("m", {.seed = 8, .repetitions = 2, .behaviors = kThree});
  for (const auto& r : reqs) ASSERT_TRUE(Train(r).ok());
  const auto trees = Trees("m");
  const v1::JointSequence good = reqs[0].sequences(0);
  struct Case {
    const char* what;
    std::function<void(v1::TrainRequest&)> spoil;
    grpc::StatusCode code;
    const char* says;
  };
  auto with_seq = [&](std::function<void(v1::JointSequence&)> f) {
    return [good, f](v1::TrainRequest& r) {
      v1::JointSequence s = good;
      s.set_sequence_id(1000000 + s.sequence_id());
      f(s);
      *r.add_sequences() = good;  // a valid one first: it must not be kept either
      r.mutable_sequences(0)->set_sequence_id(2000000);
      *r.add_sequences() = s;
    };
  };
  const std::vector<Case> cases = {
      {"wrong frame count",
       with_seq([](v1::JointSequence& s) { s.mutable_frames()->RemoveLast(); }),
       grpc::StatusCode::INVALID_ARGUMENT, "sequences[1]: 14 frames"},
      {"NaN angle", with_seq([](v1::JointSequence& s) {
         s.mutable_frames(3)->set_positions_deg(1, std::nan(""));
       }),
       grpc::StatusCode::INVALID_ARGUMENT, "frames[3].positions_deg[1]"},
      {"infinite angle",
       with_seq([](v1::JointSequence& s) { s.mutable_frames(0)->set_positions_deg(0, INFINITY); }),
       grpc::StatusCode::INVALID_ARGUMENT, "infinite"},
      {"unknown joint", with_seq([](v1::JointSequence& s) { s.set_joint_names(1, "theta9"); }),
       grpc::StatusCode::INVALID_ARGUMENT, "'theta9' is not one of the session's joints"},
      {"empty label", with_seq([](v1::JointSequence& s) { s.clear_label(); }),
       grpc::StatusCode::INVALID_ARGUMENT, "label is empty"},
      {"oversized label",
       with_seq([](v1::JointSequence& s) { s.set_label(std::string(500, 'x')); }),
       grpc::StatusCode::INVALID_ARGUMENT, "label is 500 bytes"},
      {"positions and joints disagree",
       with_seq([](v1::JointSequence& s) { s.mutable_frames(2)->add_positions_deg(1); }),
       grpc::StatusCode::INVALID_ARGUMENT, "frames[2] has 3 positions for 2 joints"},
      {"missing index out of range",
       with_seq([](v1::JointSequence& s) { s.mutable_frames(2)->add_missing_joints(7); }),
       grpc::StatusCode::INVALID_ARGUMENT, "missing_joints"},
      {"oversized batch",
       [&](v1::TrainRequest& r) {
         for (int i = 0; i < 10001; ++i) {
           *r.add_sequences() = good;
           r.mutable_sequences(i)->set_sequence_id(3000000 + i);
         }
       },
       grpc::StatusCode::INVALID_ARGUMENT, "at most 10000"},
      {"iteration end skips ahead", [](v1::TrainRequest& r) { r.set_end_iteration(9); },
       grpc::StatusCode::FAILED_PRECONDITION, "skips ahead"},
      {"unknown session", [](v1::TrainRequest& r) { r.set_session("nope"); },
       grpc::StatusCode::NOT_FOUND, "no session named 'nope'"},
  };
  for (const Case& c : cases) {
    v1::TrainRequest r;
    r.set_session("m");
    c.spoil(r);
    const grpc::Status st = Train(r);
    EXPECT_EQ(st.error_code(), c.code) << c.what << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(c.says), std::string::npos)
        << c.what << ": " << st.error_message();
  }
  EXPECT_EQ(Trees("m"), trees);
  EXPECT_EQ(Get("m").sequences(), 2u * 3 * 5);
  EXPECT_EQ(Get("m").iterations_ended(), 2);
  // Sessions: a duplicate name, a bad name, bad options.
  for (auto [name, warmup, code] : {std::tuple{"m", 3, grpc::StatusCode::ALREADY_EXISTS},
                                    std::tuple{"bad name!", 3, grpc::StatusCode::INVALID_ARGUMENT},
                                    std::tuple{"ok", 0, grpc::StatusCode::INVALID_ARGUMENT}}) {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name(name);
    req.mutable_config()->mutable_oldex()->set_warmup_iterations(warmup);
    v1::Session s;
    EXPECT_EQ(learner_->CreateSession(&ctx, req, &s).error_code(), code) << name;
  }
  // The server is still there.
  EXPECT_EQ(Get("m").sequences(), 2u * 3 * 5);
}

// SessionConfig.prune: the same training gives the same full trees, served with the pruned
// view marked, and Classify stops where the view does.  Every fourth label is wrong, so the
// trees grow subtrees that only memorise noise, which the view cuts.
TEST_F(Server, APrunedSessionServesTheMarkedFullTreeAndClassifiesWithTheView) {
  Start();
  v1::SessionConfig prune;
  prune.set_prune(true);
  Create("full");
  EXPECT_TRUE(Create("view", prune).config().prune());
  for (const char* session : {"full", "view"}) {
    for (v1::TrainRequest r : PaperIterations(session, {.seed = 4, .behaviors = kThree})) {
      for (int i = 3; i < r.sequences_size(); i += 4) {
        r.mutable_sequences(i)->set_label(kThree[static_cast<std::size_t>(i + 1) % 3]);
      }
      ASSERT_TRUE(Train(r).ok());
    }
  }
  const std::vector<std::string> full = Trees("full"), view = Trees("view");
  ASSERT_EQ(full.size(), view.size());
  int marked = 0;
  for (std::size_t c = 0; c < full.size(); ++c) {
    v1::Tree f, v;
    ASSERT_TRUE(f.ParseFromString(full[c]));
    ASSERT_TRUE(v.ParseFromString(view[c]));
    for (v1::TreeNode& n : *v.mutable_nodes()) {
      marked += n.pruned();
      n.clear_pruned();
    }
    for (const v1::TreeNode& n : f.nodes()) EXPECT_FALSE(n.pruned());
    EXPECT_EQ(v.SerializeAsString(), full[c]) << "context " << c;  // the full tree is kept
  }
  EXPECT_GT(marked, 0);
  int shorter = 0;
  for (const auto& t : experiments::Simulate({.seed = 99, .behaviors = kThree})) {
    if (t.sequence.iteration < 18) continue;
    v1::ClassifyResponse answer[2];
    for (int k = 0; k < 2; ++k) {
      grpc::ClientContext ctx;
      v1::ClassifyRequest req;
      req.set_session(k == 0 ? "full" : "view");
      *req.mutable_sequence() = api::ToProto(t.sequence);
      ASSERT_TRUE(learner_->Classify(&ctx, req, &answer[k]).ok());
    }
    EXPECT_LE(answer[1].path_size(), answer[0].path_size());
    shorter += answer[1].path_size() < answer[0].path_size();
  }
  EXPECT_GT(shorter, 0);
}

TEST_F(Server, ClassifyNeedsAContextOfTheSequencesConfiguration) {
  Start();
  Create("c");
  for (const auto& r : PaperIterations("c", {.seed = 9, .repetitions = 2, .behaviors = kThree})) {
    ASSERT_TRUE(Train(r).ok());
  }
  behavior::JointSequence elbowless =
      experiments::Simulate({.seed = 1, .repetitions = 1}).front().sequence;
  elbowless.joints.pop_back();
  elbowless.angles.pop_back();
  grpc::ClientContext ctx;
  v1::ClassifyRequest req;
  req.set_session("c");
  *req.mutable_sequence() = api::ToProto(elbowless);
  v1::ClassifyResponse resp;
  const grpc::Status st = learner_->Classify(&ctx, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(st.error_message().find("{theta2}"), std::string::npos) << st.error_message();
  grpc::ClientContext ctx2;
  req.set_context(5);
  EXPECT_EQ(learner_->Classify(&ctx2, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(Server, ManyConcurrentStreamsTrainWithoutErrors) {
  Start();
  constexpr int kStreams = 50, kPerStream = 200, kSessions = 5;
  for (int s = 0; s < kSessions; ++s) Create("fleet" + std::to_string(s));
  const auto data = experiments::Simulate({.seed = 10, .repetitions = 5});
  std::atomic<int> errors{0}, acked{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kStreams; ++t) {
    threads.emplace_back([&, t] {
      grpc::ClientContext ctx;
      auto stream = learner_->StreamTrain(&ctx);
      std::thread reader([&] {
        v1::TrainResponse resp;
        while (stream->Read(&resp)) acked += static_cast<int>(resp.accepted());
      });
      for (int i = 0; i < kPerStream; ++i) {
        v1::TrainRequest r;
        r.set_session("fleet" + std::to_string(t % kSessions));
        v1::JointSequence s =
            api::ToProto(data[static_cast<std::size_t>(i) % data.size()].sequence);
        s.set_robot_id("robot" + std::to_string(t));
        s.set_sequence_id(static_cast<std::uint64_t>(i));
        *r.add_sequences() = s;
        if (!stream->Write(r)) break;
      }
      stream->WritesDone();
      reader.join();
      if (!stream->Finish().ok()) ++errors;
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(acked.load(), kStreams * kPerStream);
  std::uint64_t stored = 0;
  for (int s = 0; s < kSessions; ++s) stored += Get("fleet" + std::to_string(s)).sequences();
  EXPECT_EQ(stored, static_cast<std::uint64_t>(kStreams * kPerStream));
}

TEST_F(Server, ExportImportGivesTheSameTreesAndDeleteForgets) {
  Start();
  Create("src");
  for (const auto& r :
       PaperIterations("src", {.seed = 11, .break_at = 8, .broken = experiments::Broken::kBoth})) {
    ASSERT_TRUE(Train(r).ok());
  }
  const auto trees = Trees("src");
  v1::SessionExport exported;
  {
    grpc::ClientContext ctx;
    v1::ExportSessionRequest req;
    req.set_session("src");
    ASSERT_TRUE(admin_->ExportSession(&ctx, req, &exported).ok());
  }
  {
    grpc::ClientContext ctx;
    v1::ImportSessionRequest req;
    *req.mutable_export_() = exported;
    req.set_rename_to("copy");
    v1::Session s;
    ASSERT_TRUE(admin_->ImportSession(&ctx, req, &s).ok());
    EXPECT_EQ(s.config().oldex().rule(), v1::RULE_EVIDENCE);
  }
  EXPECT_EQ(Trees("copy"), trees);
  {
    // An export written before rules existed has none: it keeps the paper's rule, the only one
    // there was, instead of silently changing meaning.
    grpc::ClientContext ctx;
    v1::ImportSessionRequest req;
    *req.mutable_export_() = exported;
    req.mutable_export_()->mutable_config()->mutable_oldex()->set_rule(v1::RULE_UNSPECIFIED);
    req.set_rename_to("old");
    v1::Session s;
    ASSERT_TRUE(admin_->ImportSession(&ctx, req, &s).ok());
    EXPECT_EQ(s.config().oldex().rule(), v1::RULE_PAPER);
    EXPECT_EQ(s.iterations_ended(), Get("src").iterations_ended());
    grpc::ClientContext del_ctx;
    v1::DeleteSessionRequest del;
    del.set_session("old");
    v1::DeleteSessionResponse resp;
    ASSERT_TRUE(admin_->DeleteSession(&del_ctx, del, &resp).ok());
  }
  {
    grpc::ClientContext ctx;
    v1::DeleteSessionRequest req;
    req.set_session("src");
    v1::DeleteSessionResponse resp;
    ASSERT_TRUE(admin_->DeleteSession(&ctx, req, &resp).ok());
  }
  EXPECT_EQ(Stop(), 0) << server_->log();
  Start();
  grpc::ClientContext ctx;
  v1::ListSessionsResponse list;
  ASSERT_TRUE(admin_->ListSessions(&ctx, {}, &list).ok());
  ASSERT_EQ(list.sessions_size(), 1);
  EXPECT_EQ(list.sessions(0).name(), "copy");
  EXPECT_EQ(Trees("copy"), trees);
}

// HttpGet fetches http://127.0.0.1:port/path and returns the whole response.
std::string HttpGet(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return "";
  }
  const std::string req = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  if (write(fd, req.data(), req.size()) < 0) return "";
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fd, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  close(fd);
  return out;
}

// MetricValue: the value of the sample named exactly `sample` (name and labels, as printed) in
// a Prometheus text page; "" when there is no such line.  Whole lines, so `…_total 30` is not
// found in `…_total 300` and `oldex_sessions` not in `oldex_sessions_…`.
std::string MetricValue(const std::string& page, const std::string& sample) {
  std::istringstream lines(page);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind(sample + " ", 0) == 0) return line.substr(sample.size() + 1);
  }
  return "";
}

// Robots on their own hosts: every stream on its own connection, sending a window of requests
// before reading.  With one training thread busy with the others, a stream's first job takes
// several requests at once, so its first write is followed by more acknowledgements (the case
// where a buffered first write, which carries the initial metadata, failed in gRPC and the
// stream stalled after one acknowledgement: grpc/grpc#34231).
TEST_F(Server, StreamsOnTheirOwnConnectionsGetEveryAcknowledgement) {
  Start({"--training-threads", "1"});
  constexpr int kStreams = 8, kWindow = 64, kRounds = 3;
  const auto data = experiments::Simulate({.seed = 11, .repetitions = 5});
  for (int t = 0; t < kStreams; ++t) Create("robot" + std::to_string(t));
  std::vector<int> acked(kStreams, 0);
  std::vector<grpc::Status> finished(kStreams, grpc::Status(grpc::StatusCode::UNKNOWN, "not run"));
  std::vector<std::thread> threads;
  for (int t = 0; t < kStreams; ++t) {
    threads.emplace_back([&, t] {
      grpc::ChannelArguments args;
      args.SetInt("oldex.test.connection", t);  // a channel of its own: its own connection
      auto learner = v1::Learner::NewStub(testing::TestChannel(server_->address(), args));
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
      auto stream = learner->StreamTrain(&ctx);
      std::uint64_t id = 0;
      bool open = true;  // the stream takes writes
      for (int round = 0; round < kRounds && open; ++round) {
        for (int i = 0; i < kWindow && open; ++i, ++id) {
          v1::TrainRequest r;
          r.set_session("robot" + std::to_string(t));
          r.set_request_id(id + 1);
          v1::JointSequence s = api::ToProto(data[id % data.size()].sequence);
          s.set_robot_id("robot" + std::to_string(t));
          s.set_sequence_id(id + 1);
          *r.add_sequences() = s;
          open = stream->Write(r);
        }
        v1::TrainResponse resp;
        for (int i = 0; i < kWindow && stream->Read(&resp); ++i) ++acked[t];
      }
      stream->WritesDone();
      finished[t] = stream->Finish();
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < kStreams; ++t) {
    EXPECT_TRUE(finished[t].ok()) << "stream " << t << ": " << finished[t].error_message();
    EXPECT_EQ(acked[t], kWindow * kRounds) << "stream " << t;
    EXPECT_EQ(Get("robot" + std::to_string(t)).sequences(),
              static_cast<std::uint64_t>(kWindow * kRounds));
  }
}

TEST_F(Server, ServesPrometheusMetricsWhenAsked) {
  const int port = testing::FreePort();
  server_ = std::make_unique<ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", data(), "--metrics-listen",
                                             "127.0.0.1:" + std::to_string(port)});
  ASSERT_TRUE(server_->started()) << server_->log();
  channel_ = testing::TestChannel(server_->address());
  learner_ = v1::Learner::NewStub(channel_);
  admin_ = v1::Admin::NewStub(channel_);
  Create("p");
  for (const auto& r : PaperIterations("p", {.seed = 2, .repetitions = 2, .behaviors = kThree})) {
    ASSERT_TRUE(Train(r).ok());
  }
  ASSERT_TRUE(
      Train(PaperIterations("p", {.seed = 2, .repetitions = 1, .behaviors = kThree})[0]).ok());
  grpc::ClientContext unknown;
  v1::GetSessionRequest nope;
  nope.set_session("nope");
  v1::Session ignored;
  EXPECT_EQ(admin_->GetSession(&unknown, nope, &ignored).error_code(), grpc::StatusCode::NOT_FOUND);
  // Classify's handler time is observed for every call, a refused one too.
  for (const char* session : {"p", "p", "nope"}) {
    grpc::ClientContext ctx;
    v1::ClassifyRequest req;
    req.set_session(session);
    *req.mutable_sequence() =
        api::ToProto(experiments::Simulate({.seed = 5, .behaviors = kThree}).front().sequence);
    v1::ClassifyResponse resp;
    EXPECT_EQ(learner_->Classify(&ctx, req, &resp).ok(), std::string(session) == "p");
  }
  // The streams count themselves (no interceptor runs on them): each call once, by its end.
  for (const char* session : {"", "nope"}) {
    grpc::ClientContext ctx;
    auto stream = learner_->StreamTrain(&ctx);
    if (*session != 0) {
      v1::TrainRequest req;
      req.set_session(session);
      stream->Write(req);
    }
    stream->WritesDone();
    v1::TrainResponse resp;
    while (stream->Read(&resp)) {
    }
    EXPECT_EQ(stream->Finish().error_code(),
              *session != 0 ? grpc::StatusCode::NOT_FOUND : grpc::StatusCode::OK);
  }
  for (const char* session : {"p", "nope"}) {
    grpc::ClientContext ctx;
    auto stream = v1::RobotLink::NewStub(channel_)->Connect(&ctx);
    v1::RobotMessage hello;
    hello.mutable_hello()->set_robot_id("r1");
    hello.mutable_hello()->set_session(session);
    stream->Write(hello);
    stream->WritesDone();
    v1::ServerCommand c;
    while (stream->Read(&c)) {
    }
    EXPECT_EQ(stream->Finish().error_code(),
              std::string(session) == "p" ? grpc::StatusCode::OK : grpc::StatusCode::NOT_FOUND);
  }
  const std::string page = HttpGet(port, "/metrics");
  for (const char* method : {"Learner/StreamTrain", "RobotLink/Connect"}) {
    for (const char* code : {"0", "5"}) {
      EXPECT_EQ(MetricValue(page, absl::StrCat("oldex_rpc_calls_total{code=\"", code,
                                               "\",method=\"/oldex.v1.", method, "\"}")),
                "1")
          << method << " " << code << "\n"
          << page;
    }
  }
  EXPECT_EQ(MetricValue(page, "oldex_classify_seconds_count"), "3") << page;
  EXPECT_EQ(MetricValue(page, "oldex_classify_cpu_seconds_count"), "3") << page;
  // The handler's thread ran for part of its time, never more (to the clocks' microsecond).
  const double wall = std::stod(MetricValue(page, "oldex_classify_seconds_sum"));
  const double cpu = std::stod(MetricValue(page, "oldex_classify_cpu_seconds_sum"));
  EXPECT_GT(cpu, 0);
  EXPECT_LE(cpu, wall + 1e-6);
  // docs/server.md's command I reads both histograms off this page.
  const auto tail = oldex::testing::RunCommand(std::string("/usr/bin/python3 ") + CLASSIFY_TAIL +
                                               " --metrics 127.0.0.1:" + std::to_string(port) +
                                               " --seconds 0.1 2>&1");
  EXPECT_EQ(tail.exit_code, 0) << tail.out;
  EXPECT_NE(tail.out.find("oldex_classify_seconds: no calls in the window"), std::string::npos)
      << tail.out;
  EXPECT_NE(tail.out.find("oldex_classify_cpu_seconds: no calls in the window"), std::string::npos)
      << tail.out;
  EXPECT_EQ(MetricValue(page, "oldex_sequences_trained_total"), "30") << page;
  EXPECT_EQ(MetricValue(page, "oldex_sequences_duplicate_total"), "15") << page;
  EXPECT_EQ(
      MetricValue(page, "oldex_rpc_calls_total{code=\"0\",method=\"/oldex.v1.Learner/Train\"}"),
      "3")
      << page;
  // Every service's calls are counted, failures included (NOT_FOUND = 5).
  EXPECT_EQ(
      MetricValue(page, "oldex_rpc_calls_total{code=\"5\",method=\"/oldex.v1.Admin/GetSession\"}"),
      "1")
      << page;
  EXPECT_EQ(MetricValue(page, "oldex_sessions"), "1") << page;
  // The gauge is read at every scrape: a deleted session is gone from it.
  Create("q");
  EXPECT_EQ(MetricValue(HttpGet(port, "/metrics"), "oldex_sessions"), "2");
  grpc::ClientContext del_ctx;
  v1::DeleteSessionRequest del;
  del.set_session("q");
  v1::DeleteSessionResponse deleted;
  ASSERT_TRUE(admin_->DeleteSession(&del_ctx, del, &deleted).ok());
  EXPECT_EQ(MetricValue(HttpGet(port, "/metrics"), "oldex_sessions"), "1");
}

TEST_F(Server, ReadsAConfigFileAndFlagsWinOverIt) {
  const auto config = Write("server.txtpb",
                            "# settings\n"
                            "listen: \"127.0.0.1:1\"   # the test's --listen wins\n"
                            "limits { max_sequences_per_request: 7 }\n");
  server_ = std::make_unique<ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", data(), "--config", config.string()});
  ASSERT_TRUE(server_->started()) << server_->log();
  channel_ = testing::TestChannel(server_->address());
  learner_ = v1::Learner::NewStub(channel_);
  admin_ = v1::Admin::NewStub(channel_);
  Create("c");
  const auto reqs = PaperIterations("c", {.seed = 2, .repetitions = 1, .behaviors = kThree});
  const grpc::Status st = Train(reqs[0]);  // 15 sequences
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("at most 7"), std::string::npos) << st.error_message();

  const auto bad = Write("bad.txtpb", "limits {\n  max_sequences_per_request: \"many\"\n}\n");
  const auto r =
      oldex::testing::RunCommand(std::string(OLDEX_SERVER) + " --config " + bad.string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find(bad.string() + ":2:30:"), std::string::npos) << r.out;

  // A value the flag's range would refuse is refused from the file too.
  const auto far = Write("far.txtpb", "commit_window_ms: 5000\n");
  const auto f = oldex::testing::RunCommand(std::string(OLDEX_SERVER) + " --config " +
                                            far.string() + " --check-config 2>&1");
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_NE(f.out.find("commit_window_ms 5000 is not in 0..1000"), std::string::npos) << f.out;
}

// Sequences whose label alternates as their angles rise make ITI's tree a chain, one level
// per sequence; at the depth limit the tree stops, and the server says so once, not at every
// iteration.
TEST_F(Server, ATreeAtTheDepthLimitIsLoggedOnce) {
  ASSERT_NO_FATAL_FAILURE(Start());
  Create("chain");
  v1::TrainRequest r;
  r.set_session("chain");
  for (int i = 0; i < 240; ++i) {
    v1::JointSequence* s = r.add_sequences();
    s->set_robot_id("r");
    s->set_sequence_id(static_cast<std::uint64_t>(i));
    s->set_label(i % 2 ? "odd" : "even");
    s->add_joint_names("theta2");
    s->add_joint_names("theta3");
    for (int f = 0; f < 15; ++f) {
      v1::Frame* frame = s->add_frames();
      frame->add_positions_deg(0.25 * i);
      frame->add_positions_deg(0.25 * i);
    }
    if (i % 60 == 59) {
      r.set_end_iteration(i / 60 + 1);
      ASSERT_TRUE(Train(r).ok());
      r.clear_sequences();
    }
  }
  const std::string said =
      "context 0's tree reached the depth limit (100 levels); leaves there that hold more than "
      "one class, which ITI without the limit may split further: 1 ";
  const std::string log = server_->log();
  const std::size_t at = log.find(said);
  EXPECT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find(said, at + 1), std::string::npos) << "said twice: " << log;
}

// Refused calls, unary and streams, are logged with their method, peer, code and message, once
// per kind (method and code) per 10 s however often a client repeats them
// (server/services/refusal_log.h).
TEST_F(Server, RefusedCallsAreLoggedOnceAKindWithoutFloodingTheLog) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::TrainRequest r = PaperIterations("nowhere", {.seed = 3, .repetitions = 1}).front();
  for (int i = 0; i < 30; ++i) ASSERT_EQ(Train(r).error_code(), grpc::StatusCode::NOT_FOUND);
  grpc::ClientContext ctx;
  v1::ClassifyRequest c;
  c.set_session("nowhere");
  *c.mutable_sequence() = r.sequences(0);
  v1::ClassifyResponse resp;
  ASSERT_EQ(learner_->Classify(&ctx, c, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  // A stream to the missing session, refused as it ends.
  for (int i = 0; i < 3; ++i) {
    grpc::ClientContext sctx;
    testing::WithCallDeadline(sctx);
    auto stream = learner_->StreamTrain(&sctx);
    stream->Write(r);
    stream->WritesDone();
    v1::TrainResponse ignored;
    while (stream->Read(&ignored)) {
    }
    ASSERT_EQ(stream->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
  }
  EXPECT_EQ(server_->LogLinesWith({"/oldex.v1.Learner/Train from ipv4:127.0.0.1:",
                                   "refused: NOT_FOUND: ", "'nowhere'"}),
            1)
      << server_->log();
  EXPECT_EQ(server_->LogLinesWith({"/oldex.v1.Learner/Classify from ipv4:127.0.0.1:",
                                   "refused: NOT_FOUND: ", "'nowhere'"}),
            1)
      << server_->log();
  EXPECT_EQ(server_->LogLinesWith({"/oldex.v1.Learner/StreamTrain from ipv4:127.0.0.1:",
                                   "refused: NOT_FOUND: ", "'nowhere'"}),
            1)
      << server_->log();
  EXPECT_EQ(server_->LogLinesWith({"refused"}), 3) << server_->log();
}

TEST_F(Server, AnOversizedMessageIsRefusedAndTheServerCarriesOn) {
  server_ = std::make_unique<ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", data(), "--max-message-bytes", "65536"});
  ASSERT_TRUE(server_->started()) << server_->log();
  channel_ = testing::TestChannel(server_->address());
  learner_ = v1::Learner::NewStub(channel_);
  admin_ = v1::Admin::NewStub(channel_);
  Create("big");
  v1::TrainRequest r = PaperIterations("big", {.seed = 2, .repetitions = 1})[0];  // 45 sequences
  while (r.ByteSizeLong() < 70000) {
    const v1::JointSequence s = r.sequences(0);
    *r.add_sequences() = s;
    r.mutable_sequences(r.sequences_size() - 1)->set_sequence_id(1000 + r.sequences_size());
  }
  EXPECT_EQ(Train(r).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(Get("big").sequences(), 0u);
  EXPECT_TRUE(Train(PaperIterations("big", {.seed = 2, .repetitions = 1})[0]).ok());
  EXPECT_EQ(Get("big").sequences(), 45u);
  // An export larger than a reply may be says which setting to raise.
  for (const v1::TrainRequest& t : PaperIterations("big", {.seed = 3, .repetitions = 8})) {
    ASSERT_TRUE(Train(t).ok());
  }
  const std::uint64_t stored = Get("big").sequences();
  ASSERT_GT(stored, 300u);  // ~100 KB of log: more than a reply may be
  grpc::ClientContext ctx;
  v1::ExportSessionRequest req;
  req.set_session("big");
  v1::SessionExport exported;
  const grpc::Status s = admin_->ExportSession(&ctx, req, &exported);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("more than this server's largest reply (--max-message-bytes "
                                   "65536); start the server with a larger --max-message-bytes"),
            std::string::npos)
      << s.error_message();
  EXPECT_NE(s.error_message().find("session 'big' exports to "), std::string::npos)
      << s.error_message();
  EXPECT_EQ(Get("big").sequences(), stored);
}

TEST_F(Server, AnOlderStoreIsMigratedOnceAndSaysSo) {
  std::filesystem::create_directories(data());
  ASSERT_NO_FATAL_FAILURE(testing::WriteVersionOneStore(
      (std::filesystem::path(data()) / "oldex.db").string(), 4096, false));
  ASSERT_NO_FATAL_FAILURE(Start());
  EXPECT_NE(server_->log().find(
                absl::StrCat("from schema version 1 to ", server::SqliteStore::kSchemaVersion)),
            std::string::npos)
      << server_->log();
  // The migrated store takes a session's sequences and keeps them.
  Create("s");
  std::uint64_t sent = 0;
  for (const v1::TrainRequest& r : PaperIterations("s", {.seed = 3, .behaviors = kThree})) {
    ASSERT_TRUE(Train(r).ok());
    sent += static_cast<std::uint64_t>(r.sequences_size());
  }
  ASSERT_EQ(Stop(), 0) << server_->log();
  ASSERT_NO_FATAL_FAILURE(Start());
  EXPECT_EQ(server_->log().find("migrated"), std::string::npos) << server_->log();
  EXPECT_EQ(Get("s").sequences(), sent);
}

TEST_F(Server, ACorruptStoreIsRefusedAndLeftUntouched) {
  std::filesystem::create_directories(data());
  const std::string garbage(8192, '\x5a');
  std::ofstream(std::filesystem::path(data()) / "oldex.db", std::ios::binary) << garbage;
  ServerProcess server(OLDEX_SERVER, {"--data-dir", data()}, std::chrono::seconds(10));
  EXPECT_FALSE(server.started());
  EXPECT_NE(server.log().find("not an oldex store"), std::string::npos) << server.log();
  EXPECT_EQ(testing::ReadFile(std::filesystem::path(data()) / "oldex.db"), garbage);
}

}  // namespace
}  // namespace oldex
