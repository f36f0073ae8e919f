// Limits against the real oldex-server (docs/server.md, "Limits"): a connection over its
// request rate gets RESOURCE_EXHAUSTED while another connection goes on; a stream over its
// session's rate is slowed down, not failed; a session holding more than its backlog refuses
// the excess and stores none of it, while other sessions train.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "common/api/sequence_proto.h"
#include "common/behavior/simulator.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "tests/testing/server_process.h"

namespace oldex {
namespace {

class Limits : public testing::ScratchDir {
 protected:
  void Start(std::vector<std::string> flags) {
    flags.insert(flags.begin(), {"--data-dir", (dir_ / "var").string()});
    server_ = std::make_unique<testing::ServerProcess>(OLDEX_SERVER, flags);
    ASSERT_TRUE(server_->started()) << server_->log();
  }
  // A channel with its own connection (channels otherwise share one per target).
  std::shared_ptr<grpc::Channel> Connection() {
    grpc::ChannelArguments a;
    a.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    return grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), a);
  }
  void Create(const std::string& name) {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name(name);
    v1::Session s;
    ASSERT_TRUE(v1::Learner::NewStub(Connection())->CreateSession(&ctx, req, &s).ok());
  }
  // A request of `n` sequences with ids from `first`.
  static v1::TrainRequest Request(const std::string& session, std::uint64_t first, int n) {
    static const auto data = behavior::Simulate({.seed = 1});
    v1::TrainRequest r;
    r.set_session(session);
    r.set_request_id(first);
    for (int i = 0; i < n; ++i) {
      v1::JointSequence* s = r.add_sequences();
      *s = api::ToProto(data[(first + static_cast<std::uint64_t>(i)) % data.size()].sequence);
      s->set_robot_id("r");
      s->set_sequence_id(first + static_cast<std::uint64_t>(i));
    }
    return r;
  }
  std::uint64_t Stored(const std::string& session) {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session(session);
    v1::Session s;
    EXPECT_TRUE(v1::Admin::NewStub(Connection())->GetSession(&ctx, req, &s).ok());
    return s.sequences();
  }
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST_F(Limits, AConnectionOverItsRateIsRefusedAndAnotherGoesOn) {
  Start({"--connection-rate", "20"});
  Create("s");
  v1::ClassifyRequest req;
  req.set_session("s");
  *req.mutable_sequence() = Request("s", 1, 1).sequences(0);
  auto flood = v1::Learner::NewStub(Connection());
  int exhausted = 0;
  std::string message;
  for (int i = 0; i < 60; ++i) {
    grpc::ClientContext ctx;
    v1::ClassifyResponse r;
    const grpc::Status st = flood->Classify(&ctx, req, &r);
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++exhausted;
      message = st.error_message();
    }
  }
  // A bucket of 20 with 20/s refilling: most of 60 quick calls are refused.
  EXPECT_GE(exhausted, 20);
  EXPECT_NE(message.find("this connection is over its 20 requests/s; retry in"), std::string::npos)
      << message;
  // Another connection is not held back by the first one's debt.
  auto other = v1::Learner::NewStub(Connection());
  for (int i = 0; i < 10; ++i) {
    grpc::ClientContext ctx;
    v1::ClassifyResponse r;
    EXPECT_NE(other->Classify(&ctx, req, &r).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
}

TEST_F(Limits, AStreamOverItsSessionsRateIsSlowedNotFailed) {
  Start({"--session-rate", "300"});
  Create("fast");
  Create("other");
  std::atomic<bool> streaming{true};
  std::atomic<int> other_refused{0}, other_ok{0};
  std::thread neighbour([&] {
    auto stub = v1::Learner::NewStub(Connection());
    for (std::uint64_t k = 1; streaming; k += 5) {
      grpc::ClientContext ctx;
      v1::TrainResponse r;
      const grpc::Status st = stub->Train(&ctx, Request("other", k, 5), &r);
      ++(st.ok() ? other_ok : other_refused);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  const auto start = std::chrono::steady_clock::now();
  grpc::ClientContext ctx;
  auto stream = v1::Learner::NewStub(Connection())->StreamTrain(&ctx);
  std::thread writer([&] {
    for (std::uint64_t k = 1; k <= 900; ++k) ASSERT_TRUE(stream->Write(Request("fast", k, 1)));
    stream->WritesDone();
  });
  int acked = 0;
  v1::TrainResponse r;
  while (stream->Read(&r)) acked += static_cast<int>(r.accepted());
  writer.join();
  const grpc::Status st = stream->Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  streaming = false;
  neighbour.join();
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(acked, 900);
  // 300 at once (the burst), then 600 at 300/s: at least 2 s, whatever the machine.
  EXPECT_GE(seconds, 1.9);
  EXPECT_EQ(Stored("fast"), 900u);
  EXPECT_GT(other_ok.load(), 0);
  EXPECT_EQ(other_refused.load(), 0) << "the other session has a rate of its own";
}

TEST_F(Limits, ASessionOverItsBacklogRefusesTheExcessAndStoresNoneOfIt) {
  Start({"--max-session-backlog", "300"});
  Create("busy");
  Create("quiet");
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<int> refused{0};
  std::string message;
  std::mutex mu;
  std::atomic<std::uint64_t> next_id{1};
  for (int round = 0; round < 40 && refused == 0; ++round) {
    std::vector<std::thread> clients;
    for (int c = 0; c < 6; ++c) {
      clients.emplace_back([&] {
        auto stub = v1::Learner::NewStub(Connection());
        grpc::ClientContext ctx;
        v1::TrainResponse r;
        const grpc::Status st = stub->Train(&ctx, Request("busy", next_id.fetch_add(200), 200), &r);
        if (st.ok()) {
          accepted += r.accepted();
        } else if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
          ++refused;
          std::lock_guard lock(mu);
          message = st.error_message();
        } else {
          ADD_FAILURE() << st.error_message();
        }
      });
    }
    for (auto& t : clients) t.join();
  }
  ASSERT_GT(refused.load(), 0) << "six concurrent 200-sequence requests never exceeded 300";
  EXPECT_NE(message.find("sequences waiting to train (at most 300); nothing of this request"),
            std::string::npos)
      << message;
  EXPECT_EQ(Stored("busy"), accepted.load()) << "a refused request stored nothing";
  grpc::ClientContext ctx;
  v1::TrainResponse r;
  EXPECT_TRUE(v1::Learner::NewStub(Connection())->Train(&ctx, Request("quiet", 1, 50), &r).ok());
}

}  // namespace
}  // namespace oldex
