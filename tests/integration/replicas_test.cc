// Several oldex-server processes on one PostgreSQL (docs/server.md, "Several servers"): each
// session has one owner; a call to another server is redirected with the owner's address, and
// oldexctl and robotd's link follow it; kill -9 of an owner during a stream and the other server
// takes the session over once the lease expires, with every acknowledged sequence there and
// the trees of an uninterrupted session.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "robotd/link/link_client.h"
#include "tests/testing/channel.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/postgres_cluster.h"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace oldex {
namespace {

using testing::ServerProcess;

constexpr double kLeaseSeconds = 2;

// Replica: one server process and its stubs.
struct Replica {
  std::unique_ptr<ServerProcess> process;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Learner::Stub> learner;
  std::unique_ptr<v1::Admin::Stub> admin;
  std::string address() const { return process->address(); }
};

class Replicas : public testing::ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    ASSERT_TRUE(pg_.ok()) << pg_.error();
    const std::string db =
        std::string("r_") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::string lower;
    for (char c : db) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    pg_.CreateDatabase(lower);
    uri_ = pg_.uri(lower);
  }
  Replica Start(const std::string& name, std::vector<std::string> extra = {}) {
    Replica r;
    std::vector<std::string> args = {"--data-dir",      (dir_ / name).string(),
                                     "--store",         uri_,
                                     "--lease-seconds", std::to_string(kLeaseSeconds)};
    args.insert(args.end(), extra.begin(), extra.end());
    r.process = std::make_unique<ServerProcess>(OLDEX_SERVER, std::move(args));
    EXPECT_TRUE(r.process->started()) << r.process->log();
    r.channel = testing::TestChannel(r.address());
    r.learner = v1::Learner::NewStub(r.channel);
    r.admin = v1::Admin::NewStub(r.channel);
    return r;
  }
  // Authorize sends `token` with the call ("" sends none).
  static void Authorize(grpc::ClientContext& ctx, const std::string& token) {
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  }
  static grpc::Status Create(Replica& r, const std::string& name, const std::string& token = "") {
    grpc::ClientContext ctx;
    Authorize(ctx, token);
    v1::CreateSessionRequest req;
    req.set_name(name);
    v1::Session s;
    return r.learner->CreateSession(&ctx, req, &s);
  }
  // Train returns the status and the owner a redirect names.
  static std::pair<grpc::Status, std::string> Train(Replica& r, const v1::TrainRequest& req) {
    grpc::ClientContext ctx;
    v1::TrainResponse resp;
    const grpc::Status st = r.learner->Train(&ctx, req, &resp);
    const auto& md = ctx.GetServerTrailingMetadata();
    auto it = md.find("oldex-owner");
    return {st, it == md.end() ? "" : std::string(it->second.data(), it->second.size())};
  }
  static absl::StatusOr<v1::Session> Get(Replica& r, const std::string& name,
                                         const std::string& token = "") {
    grpc::ClientContext ctx;
    Authorize(ctx, token);
    v1::GetSessionRequest req;
    req.set_session(name);
    v1::Session s;
    const grpc::Status st = r.admin->GetSession(&ctx, req, &s);
    if (!st.ok())
      return absl::Status(static_cast<absl::StatusCode>(st.error_code()), st.error_message());
    return s;
  }
  static std::vector<std::string> Trees(Replica& r, const std::string& name) {
    std::vector<std::string> out;
    auto s = Get(r, name);
    EXPECT_TRUE(s.ok()) << s.status();
    for (std::uint32_t c = 0; s.ok() && c < s->contexts(); ++c) {
      grpc::ClientContext ctx;
      v1::GetTreeRequest req;
      req.set_session(name);
      req.set_context(static_cast<int>(c));
      v1::GetTreeResponse resp;
      EXPECT_TRUE(r.admin->GetTree(&ctx, req, &resp).ok());
      out.push_back(resp.tree().SerializeAsString());
    }
    return out;
  }

  testing::PostgresCluster& pg_ = testing::PostgresCluster::Shared();
  std::string uri_;
};

TEST_F(Replicas, EachSessionHasOneServerAndTheOtherRedirects) {
  Replica a = Start("a"), b = Start("b");
  ASSERT_TRUE(Create(a, "on-a").ok());
  ASSERT_TRUE(Create(b, "on-b").ok());
  const auto ra = testing::PaperIterations("on-a", {.seed = 1, .repetitions = 3});
  const auto rb = testing::PaperIterations("on-b", {.seed = 2, .repetitions = 3});
  EXPECT_TRUE(Train(a, ra[0]).first.ok());
  EXPECT_TRUE(Train(b, rb[0]).first.ok());
  // The wrong server answers FAILED_PRECONDITION with the owner's address, and stores nothing.
  const auto [st, owner] = Train(b, ra[1]);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << st.error_message();
  EXPECT_EQ(owner, a.address());
  EXPECT_NE(st.error_message().find(a.address()), std::string::npos) << st.error_message();
  {  // A stream is redirected the same way (it moves the owner into its trailer itself).
    grpc::ClientContext ctx;
    auto stream = b.learner->StreamTrain(&ctx);
    stream->Write(ra[1]);
    stream->WritesDone();
    v1::TrainResponse resp;
    EXPECT_FALSE(stream->Read(&resp));
    const grpc::Status streamed = stream->Finish();
    EXPECT_EQ(streamed.error_code(), grpc::StatusCode::FAILED_PRECONDITION)
        << streamed.error_message();
    EXPECT_TRUE(streamed.error_details().empty());
    const auto& md = ctx.GetServerTrailingMetadata();
    const auto it = md.find("oldex-owner");
    ASSERT_NE(it, md.end());
    EXPECT_EQ(std::string(it->second.data(), it->second.size()), a.address());
  }
  EXPECT_EQ(Get(a, "on-a")->iterations_ended(), 1);
  EXPECT_EQ(Get(b, "on-a").status().code(), absl::StatusCode::kFailedPrecondition);
  // Creating a name another server already has is ALREADY_EXISTS everywhere.
  EXPECT_EQ(Create(a, "on-b").error_code(), grpc::StatusCode::ALREADY_EXISTS);

  // oldexctl asked on the wrong server follows the redirect.
  const auto shown = testing::RunCommand(std::string(OLDEXCTL) + " session on-a --server " +
                                         b.address() + " -o json 2>&1");
  EXPECT_EQ(shown.exit_code, 0) << shown.out;
  EXPECT_NE(shown.out.find("\"name\": \"on-a\""), std::string::npos) << shown.out;
  const auto events = testing::RunCommand(std::string(OLDEXCTL) + " events on-a --server " +
                                          b.address() + " -o json 2>&1");
  EXPECT_EQ(events.exit_code, 0) << events.out;
  EXPECT_NE(events.out.find("EVENT_KIND_START"), std::string::npos) << events.out;

  // robotd's link configured with the wrong server ends up on the owner.
  robotd::LinkOptions o;
  o.server = b.address();
  o.hello.set_robot_id("r1");
  o.hello.set_session("on-a");
  o.initial_backoff = std::chrono::milliseconds(20);
  robotd::LinkClient link(o, [](const v1::ServerCommand&) { return v1::CommandDone{}; });
  link.Start();
  ASSERT_TRUE(link.WaitConnected(std::chrono::seconds(10)));
  v1::JointSequence seq = ra[1].sequences(0);
  seq.set_robot_id("r1");
  auto ticket = link.Send(seq);
  ASSERT_TRUE(ticket.ok());
  ASSERT_TRUE(link.WaitAcked(*ticket, std::chrono::seconds(10)).ok());
  link.Stop();
  EXPECT_EQ(Get(a, "on-a")->sequences(), ra[0].sequences_size() + 1u);
  // Redirects are routing: the server that sent the calls on logs no refusal for them.
  EXPECT_EQ(b.process->LogLinesWith({"refused"}), 0) << b.process->log();
  EXPECT_EQ(
      a.process->LogLinesWith({"/oldex.v1.Learner/CreateSession from ", "refused: ALREADY_EXISTS"}),
      1)
      << a.process->log();
}

TEST_F(Replicas, TheOtherServerTakesOverAfterKillNineWithNothingAcknowledgedLost) {
  Replica a = Start("a"), b = Start("b");
  ASSERT_TRUE(Create(a, "k").ok());
  ASSERT_TRUE(Create(b, "ref").ok());
  const experiments::SimulatorOptions data{
      .seed = 4, .break_at = 10, .broken = experiments::Broken::kOne};
  const auto k = testing::PaperIterations("k", data);
  std::atomic<std::size_t> acked{0};
  {
    grpc::ClientContext ctx;
    auto stream = a.learner->StreamTrain(&ctx);
    std::thread reader([&] {
      v1::TrainResponse resp;
      while (stream->Read(&resp)) acked = resp.request_id() + 1;
    });
    for (std::size_t i = 0; i < k.size(); ++i) {
      if (!stream->Write(k[i])) break;
      if (i == 8) {
        if (!testing::WaitUntil([&] { return acked >= 5; }, std::chrono::seconds(60))) {
          ADD_FAILURE() << "fewer than 5 acknowledgements in 60 s: " << acked.load();
          break;
        }
        a.process->Kill(SIGKILL);
        break;
      }
    }
    ctx.TryCancel();
    reader.join();
  }
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_GE(acked.load(), 5u);
  // Until the lease expires, b names the dead owner; then it takes the session over.
  absl::StatusOr<v1::Session> s = Get(b, "k");
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition) << s.status();
  while (!s.ok() && std::chrono::steady_clock::now() - killed < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    s = Get(b, "k");
  }
  ASSERT_TRUE(s.ok()) << s.status();
  const double takeover =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::printf("takeover after kill -9: %.2f s (lease %.1f s)\n", takeover, kLeaseSeconds);
  EXPECT_GE(takeover, kLeaseSeconds * 0.5);
  EXPECT_LT(takeover, kLeaseSeconds + 5);
  EXPECT_NE(b.process->log().find("session 'k' taken over"), std::string::npos);
  // Every acknowledged iteration is there; re-sending all of it trains the rest once.
  EXPECT_GE(static_cast<std::size_t>(s->iterations_ended()), acked.load());
  for (const auto& r : k) ASSERT_TRUE(Train(b, r).first.ok());
  EXPECT_EQ(Get(b, "k")->sequences(), 20u * 45u);
  for (const auto& r : testing::PaperIterations("ref", data)) ASSERT_TRUE(Train(b, r).first.ok());
  const auto trees = Trees(b, "ref");
  ASSERT_GE(trees.size(), 2u);  // the first context and at least one more
  EXPECT_EQ(Trees(b, "k"), trees);
}

// Tokens live in the shared store: one made on a is accepted by b, and one revoked on a is
// refused by b within the token cache's refresh (5 s, server/security/auth.h) — the reload path
// that a single server never runs.
TEST_F(Replicas, ATokenRevokedOnOneServerIsRefusedByTheOther) {
  const std::string admin_file = (dir_ / "admin.token").string();
  Replica a = Start("a", {"--auth", "--admin-token-file", admin_file});
  std::string admin = testing::ReadFile(admin_file);
  while (!admin.empty() && admin.back() == '\n') admin.pop_back();
  ASSERT_EQ(admin.size(), 6 + 16 + 1 + 64u);
  Replica b = Start("b", {"--auth", "--admin-token-file", (dir_ / "b.token").string()});
  EXPECT_FALSE(std::filesystem::exists(dir_ / "b.token")) << "b made a second first admin token";
  ASSERT_TRUE(Create(a, "s", admin).ok());
  EXPECT_EQ(Get(b, "s").status().code(), absl::StatusCode::kUnauthenticated);

  // A reader token made on a: b reloads the tokens when it meets an unknown id.
  v1::CreateTokenResponse reader;
  {
    grpc::ClientContext ctx;
    Authorize(ctx, admin);
    v1::CreateTokenRequest req;
    req.set_role(v1::TOKEN_ROLE_READER);
    ASSERT_TRUE(a.admin->CreateToken(&ctx, req, &reader).ok());
  }
  // A token b accepts gets b's answer for "s" (a redirect to its owner a, or the session should
  // b have taken it over); one it does not accept gets UNAUTHENTICATED.
  const auto on_b = [&] { return Get(b, "s", reader.token()).status(); };
  const auto accepted = [](const absl::Status& s) {
    return s.code() != absl::StatusCode::kUnauthenticated;
  };
  const auto poll = std::chrono::milliseconds(50);
  EXPECT_TRUE(testing::WaitUntil([&] { return accepted(on_b()); }, std::chrono::seconds(15), poll))
      << "b never accepted the reader token made on a: " << on_b();
  EXPECT_TRUE(accepted(Get(a, "s", reader.token()).status()));

  {
    grpc::ClientContext ctx;
    Authorize(ctx, admin);
    v1::RevokeTokenRequest req;
    req.set_id(reader.info().id());
    v1::TokenInfo info;
    ASSERT_TRUE(a.admin->RevokeToken(&ctx, req, &info).ok());
  }
  EXPECT_EQ(Get(a, "s", reader.token()).status().code(), absl::StatusCode::kUnauthenticated);
  const auto revoked = std::chrono::steady_clock::now();
  EXPECT_TRUE(testing::WaitUntil([&] { return !accepted(on_b()); }, std::chrono::seconds(15), poll))
      << "the token revoked on a still works on b after 15 s: " << on_b();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - revoked).count();
  std::printf("revocation seen by the other server after %.2f s\n", seconds);
  EXPECT_NE(on_b().message().find("has been revoked"), std::string::npos) << on_b();
  // b reloads tokens older than its refresh (5 s) at the next call: its last load was before
  // the revocation, so within 5 s and a poll — and time to spare on a loaded machine.
  EXPECT_LT(seconds, 5 + 3.0);
  // The admin token still works on both.
  EXPECT_TRUE(accepted(Get(a, "s", admin).status()));
  EXPECT_TRUE(accepted(Get(b, "s", admin).status()));
}

}  // namespace
}  // namespace oldex
