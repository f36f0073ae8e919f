// Limits against the real oldex-server (docs/server.md, "Limits"): a connection over its
// request rate gets RESOURCE_EXHAUSTED while another connection goes on; a stream over its
// session's rate is slowed down, not failed; a session holding more than its backlog refuses
// the excess and stores none of it, while other sessions train.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "tests/testing/channel.h"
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
    return testing::TestChannel(server_->address(), a);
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
    static const auto data = experiments::Simulate({.seed = 1});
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
  // StreamSeconds streams `n` one-sequence requests to `session` and returns how long until the
  // last acknowledgement; every one must be acknowledged.
  double StreamSeconds(const std::string& session, int n) {
    const auto start = std::chrono::steady_clock::now();
    grpc::ClientContext ctx;
    auto stream = v1::Learner::NewStub(Connection())->StreamTrain(&ctx);
    std::thread writer([&] {
      for (int k = 1; k <= n; ++k) {
        if (!stream->Write(Request(session, static_cast<std::uint64_t>(k), 1))) break;
      }
      stream->WritesDone();
    });
    int acked = 0;
    v1::TrainResponse r;
    while (stream->Read(&r)) acked += static_cast<int>(r.accepted());
    writer.join();
    const grpc::Status st = stream->Finish();
    EXPECT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(acked, n);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST_F(Limits, AConnectionOverItsRateIsRefusedAndAnotherGoesOn) {
  Start({"--connection-rate", "20"});
  Create("s");
  v1::ClassifyRequest req;
  req.set_session("s");
  *req.mutable_sequence() = Request("s", 1, 1).sequences(0);
  // Calls as fast as they come back for one second.  A bucket of 20 refilling at 20/s admits 21
  // at once (the call that empties it passes) and then 20 a second: over calls spanning T
  // seconds, 21 + 20 T of them, give or take one at either end.  The first call (which also
  // connects) starts the bucket and the clock only once it is answered, so connecting is not
  // counted as time; a call admitted gets the handler's answer (the session has no model yet),
  // a call refused RESOURCE_EXHAUSTED, and nothing else is expected.
  auto flood = v1::Learner::NewStub(Connection());
  auto call = [&] {
    grpc::ClientContext ctx;
    v1::ClassifyResponse r;
    return flood->Classify(&ctx, req, &r);
  };
  const grpc::Status first = call();
  ASSERT_NE(first.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << first.error_message();
  const grpc::StatusCode answered = first.error_code();
  int calls = 1, admitted = 1;
  std::string message;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(1)) {
    last = std::chrono::steady_clock::now();
    const grpc::Status st = call();
    ++calls;
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      message = st.error_message();
    } else if (st.error_code() == answered) {
      ++admitted;
    } else {
      ADD_FAILURE() << "neither answered nor refused: " << st.error_message();
    }
  }
  const double span = std::chrono::duration<double>(last - start).count();
  const double expected = 21 + 20 * span;
  std::printf("%d calls in %.3f s: %d admitted, %.1f expected\n", calls, span, admitted, expected);
  // Calls must come faster than the limit for the count to say anything (loopback calls do,
  // by far, even under the sanitizers).
  ASSERT_GT(calls, 3 * expected) << "the calls are too slow to test a rate of 20/s";
  EXPECT_GE(admitted, expected - 2);
  EXPECT_LE(admitted, expected + 2);
  EXPECT_EQ(message.rfind("this connection is over its 20 requests/s; retry in ", 0), 0u)
      << message;
  // Another connection is not held back by the first one's debt.
  auto other = v1::Learner::NewStub(Connection());
  for (int i = 0; i < 10; ++i) {
    grpc::ClientContext ctx;
    v1::ClassifyResponse r;
    EXPECT_EQ(other->Classify(&ctx, req, &r).error_code(), answered);
  }
}

TEST_F(Limits, AStreamOverItsSessionsRateIsSlowedNotFailed) {
  // The rate is set from this machine's own speed, measured first on a server without limits,
  // to a third of it at most: the floor the limiter sets is then at least twice the unlimited
  // time, so a missing limiter fails here however slow the machine is.
  constexpr int kSequences = 900;
  Start({});
  Create("control");
  const double unlimited = StreamSeconds("control", kSequences);
  const int rate = std::max(10, std::min(300, static_cast<int>(kSequences / (3 * unlimited))));
  server_.reset();
  std::filesystem::remove_all(dir_ / "var");
  Start({"--session-rate", std::to_string(rate)});
  Create("fast");
  Create("other");
  std::atomic<bool> streaming{true};
  std::atomic<int> other_refused{0}, other_ok{0};
  // The neighbour trains at a third of the rate, so its own session's bucket never refuses it.
  const auto pause = std::chrono::milliseconds(15 * 1000 / rate);
  std::thread neighbour([&] {
    auto stub = v1::Learner::NewStub(Connection());
    for (std::uint64_t k = 1; streaming; k += 5) {
      grpc::ClientContext ctx;
      v1::TrainResponse r;
      const grpc::Status st = stub->Train(&ctx, Request("other", k, 5), &r);
      ++(st.ok() ? other_ok : other_refused);
      std::this_thread::sleep_for(pause);
    }
  });
  const double limited = StreamSeconds("fast", kSequences);
  streaming = false;
  neighbour.join();
  // rate + 1 at once (the burst), then the rest at `rate`/s.
  const double floor = static_cast<double>(kSequences - rate - 1) / rate;
  std::printf("%d sequences: %.2f s unlimited, %.2f s at %d/s (at least %.2f s)\n", kSequences,
              unlimited, limited, rate, floor);
  EXPECT_GE(limited, floor * 0.98) << "an unlimited stream took " << unlimited << " s";
  EXPECT_EQ(Stored("fast"), static_cast<std::uint64_t>(kSequences));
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
