// oldex-loadgen — load for oldex-server: N robot streams (StreamTrain, pipelined, or with
// --rpc robotlink robots on RobotLink.Connect) at a target rate, plus Classify (and, for its
// floor, gRPC health checks) at a target rate; prints throughput, latency percentiles, errors,
// and the server's RSS and CPU per acknowledged sequence.  `oldex-loadgen --help` lists the
// flags.
//
// Each stream is one robot in its own session; it sends the paper's nine behaviours
// (simulated, 15 frames × theta2/theta3) and ends an iteration every --iteration-size
// sequences, so OLDEX and ITI do their real work.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "CLI/CLI.hpp"
#include "absl/strings/str_format.h"
#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "common/net/call.h"
#include "common/net/channel.h"
#include "common/util/process_cpu.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "oldex/v1/robot_link.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Flags {
  std::string server = "127.0.0.1:50051";
  int streams = 10;
  double rate = 0;  // sequences/s over all streams; 0 = as fast as acknowledgements allow
  double duration = 10;
  int batch = 1;        // sequences per request
  int window = 64;      // requests in flight per stream
  int connections = 0;  // TCP connections the streams share; 0 = one per stream
  int iteration_size = 45;
  double classify_rate = 0;
  double health_rate = 0;
  int classify_connections = 4;
  int server_pid = 0;
  std::string prefix = "load";
  std::string rpc = "streamtrain";  // or "robotlink"
  bool reconnect = false;
  bool verify = false;
  double progress_seconds = 2;
  oldex::net::ClientSecurity security;
  std::string token_file;
};

// Latencies collects samples (µs) from many threads.
class Latencies {
 public:
  void Add(double us) {
    std::lock_guard lock(mu_);
    v_.push_back(us);
  }
  std::string Summary() {
    std::lock_guard lock(mu_);
    if (v_.empty()) return "no samples";
    std::sort(v_.begin(), v_.end());
    auto q = [&](double p) {
      return v_[std::min(v_.size() - 1, static_cast<std::size_t>(p * v_.size()))];
    };
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "p50 %.0f µs, p95 %.0f µs, p99 %.0f µs, max %.0f µs (%zu samples)", q(0.5),
                  q(0.95), q(0.99), v_.back(), v_.size());
    return buf;
  }

 private:
  std::mutex mu_;
  std::vector<double> v_;
};

std::string Rss(int pid) {
  if (pid <= 0) return "unknown (pass --server-pid)";
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return line.substr(line.find_first_not_of(" \t", 6));
  }
  return "unknown (no such process)";
}

struct Totals {
  std::atomic<std::uint64_t> acked{0}, errors{0}, reconnects{0};
  std::atomic<bool> first_iteration_done{false};
};

// Channel: a channel to the server with the flags' TLS and token (exits on a bad file).
// Channels with the same arguments share one TCP connection in gRPC; a distinct `connection`
// key gives the channel a connection of its own.
std::shared_ptr<grpc::Channel> Channel(const Flags& f, const std::string& connection = "") {
  grpc::ChannelArguments args;
  if (!connection.empty()) args.SetString("oldex.loadgen.connection", connection);
  auto channel = oldex::net::OpenChannel(f.server, f.security, args);
  if (!channel.ok()) {
    std::fprintf(stderr, "oldex-loadgen: %s\n", std::string(channel.status().message()).c_str());
    std::exit(2);
  }
  return *channel;
}

// Pending is a request sent but not acknowledged yet: what it holds, so that it can be built
// again for a re-send (re-sent after a reconnect with the same id, so the server stores it
// once), and when it was first sent.
struct Pending {
  std::uint64_t first_sequence = 0;  // index of its first sequence in the stream
  int sequences = 0;
  int end_iteration = 0;  // 0: the request ends no iteration
  Clock::time_point sent;
};

// Stream is one robot's stream: its session, and the requests sent but not acknowledged yet.
struct Stream {
  std::string session;
  std::map<std::uint64_t, Pending> unacked;
  std::uint64_t next_id = 1, sequences = 0, acked_sequences = 0;
  int iteration = 0;
  // An iteration end of it is acknowledged: its session has a model to classify with.  Read
  // by the Classify calls without the stream's lock.
  std::atomic<bool> has_model{false};
};

// Next takes the stream's next request (the paper's behaviours in turn, an iteration end every
// --iteration-size sequences) and returns its id.
std::uint64_t Next(const Flags& f, Stream& st, Clock::time_point now) {
  const std::uint64_t id = st.next_id++;
  Pending& p = st.unacked[id];
  p.first_sequence = st.sequences;
  p.sequences = f.batch;
  p.sent = now;
  st.sequences += static_cast<std::uint64_t>(f.batch);
  // --batch <= --iteration-size, so a request crosses at most one iteration boundary.
  if (static_cast<int>(st.sequences / static_cast<std::uint64_t>(f.iteration_size)) >
      st.iteration) {
    p.end_iteration = ++st.iteration;
  }
  return id;
}

// Build writes request `id` into `req`, reusing the memory its last contents left there (a
// cleared protobuf message keeps its repeated fields' elements): the load generator should
// spend the cores on the server, not on allocating requests.
void Build(int index, const std::vector<oldex::v1::JointSequence>& data, const std::string& session,
           std::uint64_t id, const Pending& p, oldex::v1::TrainRequest& req) {
  req.Clear();
  req.set_session(session);
  req.set_request_id(id);
  const std::string robot = "robot-" + std::to_string(index);
  for (int b = 0; b < p.sequences; ++b) {
    const std::uint64_t k = p.first_sequence + static_cast<std::uint64_t>(b);
    oldex::v1::JointSequence* s = req.add_sequences();
    *s = data[k % data.size()];
    s->set_robot_id(robot);
    s->set_sequence_id(k + 1);
  }
  if (p.end_iteration > 0) req.set_end_iteration(p.end_iteration);
}

// Kicker runs functions at given times on one thread: the streams' pacing, their end and their
// drain deadline (the streams themselves run on gRPC's callback threads).
class Kicker {
 public:
  Kicker() : thread_([this] { Loop(); }) {}
  ~Kicker() {
    {
      std::lock_guard lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void At(Clock::time_point when, std::function<void()> f) {
    {
      std::lock_guard lock(mu_);
      due_.emplace(when, std::move(f));
    }
    cv_.notify_all();
  }

 private:
  void Loop() {
    std::unique_lock lock(mu_);
    while (!stopping_) {
      if (due_.empty()) {
        cv_.wait(lock);
        continue;
      }
      if (Clock::now() < due_.begin()->first) {
        cv_.wait_until(lock, due_.begin()->first);
        continue;
      }
      std::function<void()> f = std::move(due_.begin()->second);
      due_.erase(due_.begin());
      lock.unlock();
      f();
      f = nullptr;
      lock.lock();
    }
  }
  std::mutex mu_;
  std::condition_variable cv_;
  std::multimap<Clock::time_point, std::function<void()>> due_;
  bool stopping_ = false;
  std::thread thread_;  // last: starts once the rest is built
};

// TrainCall is one StreamTrain call as a callback reactor: one write and one read in flight,
// the next request written as soon as the window has room (and, with --rate, when it is due).
// It lives in a shared_ptr so that the Kicker's pending calls keep it alive.
class TrainCall final
    : public grpc::ClientBidiReactor<oldex::v1::TrainRequest, oldex::v1::TrainResponse>,
      public std::enable_shared_from_this<TrainCall> {
 public:
  TrainCall(const Flags& f, int index, const std::vector<oldex::v1::JointSequence>& data,
            Stream& st, Clock::time_point end, Clock::time_point drain, Totals& totals,
            Latencies& ack, Kicker& kicker)
      : f_(f),
        index_(index),
        data_(data),
        st_(st),
        end_(end),
        drain_(drain),
        totals_(totals),
        ack_(ack),
        kicker_(kicker) {}

  // Run runs the call until `end` (then until every request is acknowledged, up to the drain
  // deadline); false if the call broke first.
  bool Run(oldex::v1::Learner::Stub& stub) {
    ctx_.AddMetadata(oldex::net::kSessionMetadata, st_.session);
    // Everything unacknowledged goes first, in order.
    for (const auto& entry : st_.unacked) resend_.push_back(entry.first);
    start_ = Clock::now();
    first_ = st_.sequences;
    stub.async()->StreamTrain(&ctx_, this);
    AddHold();  // writes start outside reactions (the Kicker): released once writing is over
    StartRead(&response_);
    StartCall();
    auto self = shared_from_this();
    kicker_.At(end_, [self] { self->Kick(); });
    kicker_.At(drain_, [self] { self->ctx_.TryCancel(); });  // a no-op once the call is over
    Kick();
    std::unique_lock lock(mu_);
    done_cv_.wait(lock, [&] { return done_; });
    if (!status_.ok() && status_.error_code() != grpc::StatusCode::CANCELLED) {
      std::fprintf(stderr, "oldex-loadgen: stream %d: %s\n", index_,
                   oldex::net::ExplainFailure(f_.server, f_.security, status_).c_str());
    }
    return status_.ok() && st_.unacked.empty();
  }

  void OnReadDone(bool ok) override {
    std::unique_lock lock(mu_);
    if (!ok) {
      reading_done_ = true;  // the stream ended (or failed): stop writing
    } else {
      const auto now = Clock::now();
      auto it = st_.unacked.find(response_.request_id());
      if (it != st_.unacked.end()) {  // the first acknowledgement of this request
        ack_.Add(std::chrono::duration<double, std::micro>(now - it->second.sent).count());
        const auto n = static_cast<std::uint64_t>(it->second.sequences);
        st_.acked_sequences += n;
        totals_.acked += n;
        st_.unacked.erase(it);
      }
      if (response_.iterations_ended() > 0) {
        st_.has_model = true;  // before the flag the Classify calls wait for
        totals_.first_iteration_done = true;
      }
      StartRead(&response_);
    }
    PumpAndUnlock(lock);
  }
  void OnWriteDone(bool ok) override {
    std::unique_lock lock(mu_);
    write_in_flight_ = false;
    if (!ok) reading_done_ = true;  // the call is broken: its status says why
    PumpAndUnlock(lock);
  }
  void OnDone(const grpc::Status& status) override {
    std::lock_guard lock(mu_);
    status_ = status;
    done_ = true;
    done_cv_.notify_all();
  }

 private:
  void Kick() {
    std::unique_lock lock(mu_);
    kick_pending_ = false;
    PumpAndUnlock(lock);
  }

  // PumpAndUnlock writes the next request if one may go, or closes the writing side once the
  // stream is over; releases `lock` (and the hold, once writing is over).
  void PumpAndUnlock(std::unique_lock<std::mutex>& lock) {
    bool release = false;
    if (!writes_closed_ && !write_in_flight_) {
      const auto now = Clock::now();
      if (!resend_.empty() && !reading_done_) {
        const std::uint64_t id = resend_.front();
        resend_.pop_front();
        Build(index_, data_, st_.session, id, st_.unacked.at(id), out_);
        Write();
      } else if (reading_done_ || now >= end_) {
        if (reading_done_ || st_.unacked.empty() || now >= drain_) {
          writes_closed_ = release = true;
          if (!reading_done_) StartWritesDone();
        }
      } else if (st_.unacked.size() < static_cast<std::size_t>(f_.window)) {
        const double per_stream = f_.rate > 0 ? f_.rate / f_.streams : 0;
        const auto due =
            per_stream > 0
                ? start_ +
                      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                          static_cast<double>(st_.sequences - first_) / per_stream))
                : now;
        if (due <= now) {
          const std::uint64_t id = Next(f_, st_, now);
          Build(index_, data_, st_.session, id, st_.unacked.at(id), out_);
          Write();
        } else if (!kick_pending_) {  // pace: sequence k is due at k / rate
          kick_pending_ = true;
          auto self = shared_from_this();
          kicker_.At(due, [self] { self->Kick(); });
        }
      }
    }
    lock.unlock();
    if (release) RemoveHold();
  }
  void Write() {
    write_in_flight_ = true;
    StartWrite(&out_);
  }

  const Flags& f_;
  const int index_;
  const std::vector<oldex::v1::JointSequence>& data_;
  Stream& st_;  // guarded by mu_ while the call runs
  const Clock::time_point end_, drain_;
  Totals& totals_;
  Latencies& ack_;
  Kicker& kicker_;
  grpc::ClientContext ctx_;

  std::mutex mu_;
  std::condition_variable done_cv_;
  std::deque<std::uint64_t> resend_;  // ids of requests to send again, in order
  oldex::v1::TrainRequest out_;       // the write in flight
  oldex::v1::TrainResponse response_;
  Clock::time_point start_;
  std::uint64_t first_ = 0;
  bool write_in_flight_ = false, writes_closed_ = false, reading_done_ = false;
  bool kick_pending_ = false, done_ = false;
  grpc::Status status_;
};

// CreateSession creates the stream's session (one that exists is fine).
bool CreateSession(oldex::v1::Learner::Stub& stub, const std::string& session) {
  grpc::ClientContext ctx;
  oldex::v1::CreateSessionRequest req;
  req.set_name(session);
  oldex::v1::Session s;
  const grpc::Status st = stub.CreateSession(&ctx, req, &s);
  if (!st.ok() && st.error_code() != grpc::StatusCode::ALREADY_EXISTS) {
    std::fprintf(stderr, "oldex-loadgen: CreateSession %s: %s\n", session.c_str(),
                 st.error_message().c_str());
    return false;
  }
  return true;
}

void RunStream(const Flags& f, int index, const std::vector<oldex::v1::JointSequence>& data,
               Clock::time_point end, Totals& totals, Latencies& ack, Kicker& kicker, Stream& st) {
  // Like robots on their own hosts, each stream has its own connection unless --connections
  // makes them share.
  const int connection = f.connections > 0 ? index % f.connections : index;
  auto stub = oldex::v1::Learner::NewStub(Channel(f, "stream-" + std::to_string(connection)));
  st.session = f.prefix + "-" + std::to_string(index);
  // With --reconnect a broken call (a server restarting) is retried until the end, and then
  // for up to 30 s more to get every request acknowledged.
  const auto drain = end + std::chrono::seconds(f.reconnect ? 30 : 10);
  auto backoff = std::chrono::milliseconds(100);
  bool created = false;
  for (;;) {
    created = created || CreateSession(*stub, st.session);
    if (created && std::make_shared<TrainCall>(f, index, data, st, end, drain, totals, ack, kicker)
                       ->Run(*stub)) {
      return;
    }
    if (!f.reconnect || Clock::now() >= drain) break;
    ++totals.reconnects;
    std::this_thread::sleep_for(backoff);
    backoff = std::min(backoff * 2, std::chrono::milliseconds(2000));
  }
  ++totals.errors;
}

// EndIteration ends the stream's iteration `iteration` with a Learner.Train call, as the chain
// does on the server for robots; false (counted as an error) if the server refuses it.
bool EndIteration(oldex::v1::Learner::Stub& learner, Stream& st, int iteration, Totals& totals) {
  grpc::ClientContext ctx;
  oldex::v1::TrainRequest req;
  req.set_session(st.session);
  req.set_end_iteration(iteration);
  oldex::v1::TrainResponse r;
  const grpc::Status s = learner.Train(&ctx, req, &r);
  if (!s.ok()) {
    std::fprintf(stderr, "oldex-loadgen: %s: ending iteration %d: %s\n", st.session.c_str(),
                 iteration, s.error_message().c_str());
    return false;
  }
  st.has_model = true;
  totals.first_iteration_done = true;
  return true;
}

// RunRobot is one stream as a robot daemon talks to the server: RobotLink.Connect with a
// RobotHello as robot-INDEX of its session, then observations (one sequence each, --window in
// flight, paced by --rate) acknowledged by Ack; when the observation that completes an
// iteration is acknowledged, the iteration is ended with Learner.Train.  One thread per robot,
// on the synchronous API (a robot has one link).  No --reconnect: a broken link is an error.
void RunRobot(const Flags& f, int index, const std::vector<oldex::v1::JointSequence>& data,
              Clock::time_point end, Totals& totals, Latencies& ack, Stream& st) {
  const int connection = f.connections > 0 ? index % f.connections : index;
  auto channel = Channel(f, "stream-" + std::to_string(connection));
  auto learner = oldex::v1::Learner::NewStub(channel);
  st.session = f.prefix + "-" + std::to_string(index);
  if (!CreateSession(*learner, st.session)) {
    ++totals.errors;
    return;
  }
  grpc::ClientContext ctx;
  ctx.AddMetadata(oldex::net::kSessionMetadata, st.session);
  ctx.set_deadline(std::chrono::system_clock::now() + (end - Clock::now()) +
                   std::chrono::seconds(10));  // the drain's bound
  auto link = oldex::v1::RobotLink::NewStub(channel)->Connect(&ctx);
  oldex::v1::RobotMessage out;
  out.mutable_hello()->set_robot_id("robot-" + std::to_string(index));
  out.mutable_hello()->set_session(st.session);
  *out.mutable_hello()->mutable_joint_names() = data.front().joint_names();
  oldex::v1::ServerCommand in;
  bool ok = link->Write(out) && link->Read(&in) && in.has_welcome();
  const auto start = Clock::now();
  const double per_stream = f.rate > 0 ? f.rate / f.streams : 0;
  std::string refused;
  while (ok && refused.empty()) {
    const auto now = Clock::now();
    if (now < end && st.unacked.size() < static_cast<std::size_t>(f.window)) {
      const auto due =
          per_stream > 0
              ? start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                            static_cast<double>(st.sequences) / per_stream))
              : now;
      if (due <= now) {
        const std::uint64_t id = Next(f, st, now);  // --batch 1: the id is the sequence's
        *out.mutable_observation() = data[(id - 1) % data.size()];
        out.mutable_observation()->set_robot_id("robot-" + std::to_string(index));
        out.mutable_observation()->set_sequence_id(id);
        ok = link->Write(out);
        continue;
      }
      if (st.unacked.empty()) {
        std::this_thread::sleep_until(due);
        continue;
      }
    }
    if (st.unacked.empty()) break;  // past the end, everything acknowledged
    ok = link->Read(&in);
    if (!ok || !in.has_ack()) continue;  // a command: a load robot performs nothing
    auto it = st.unacked.find(in.ack().sequence_id());
    if (it == st.unacked.end()) continue;
    refused = in.ack().rejected();
    ack.Add(std::chrono::duration<double, std::micro>(Clock::now() - it->second.sent).count());
    ++st.acked_sequences;
    ++totals.acked;
    const int iteration = it->second.end_iteration;
    st.unacked.erase(it);
    if (iteration > 0 && !EndIteration(*learner, st, iteration, totals)) refused = "iteration";
  }
  if (ok) link->WritesDone();
  while (ok && link->Read(&in)) {
  }
  const grpc::Status status = link->Finish();
  if (!refused.empty() || !ok || !status.ok()) {
    if (!refused.empty() && refused != "iteration") {
      std::fprintf(stderr, "oldex-loadgen: robot %d: an observation was refused: %s\n", index,
                   refused.c_str());
    } else if (!status.ok()) {
      std::fprintf(stderr, "oldex-loadgen: robot %d: %s\n", index,
                   oldex::net::ExplainFailure(f.server, f.security, status).c_str());
    }
    ++totals.errors;
  }
}

// VerifyResult: what --verify found against the sessions' stored counts.
struct VerifyResult {
  std::uint64_t lost = 0;      // acknowledged, not stored
  std::uint64_t repeated = 0;  // stored beyond what was sent: a sequence trained twice
};

// Verify compares what each session stored with what its stream was acknowledged and sent.  The
// server trains a (robot, sequence id) once, so a session must hold at least what was
// acknowledged to it (else some were lost) and at most what was sent to it (else some were
// trained twice after a reconnect re-sent them); a stream with no request left in flight must
// hold exactly what was acknowledged.  The sessions must have started empty (their names are the
// run's own, --prefix).
VerifyResult Verify(const Flags& f, const std::vector<Stream>& streams) {
  auto stub = oldex::v1::Admin::NewStub(Channel(f));
  std::uint64_t acked = 0, stored = 0, in_flight = 0;
  VerifyResult r;
  for (const Stream& st : streams) {
    grpc::ClientContext ctx;
    oldex::v1::GetSessionRequest req;
    req.set_session(st.session);
    oldex::v1::Session s;
    if (const grpc::Status g = stub->GetSession(&ctx, req, &s); !g.ok()) {
      std::fprintf(stderr, "oldex-loadgen: verify %s: %s\n", st.session.c_str(),
                   g.error_message().c_str());
      r.lost += st.acked_sequences;
      continue;
    }
    const std::uint64_t sent = st.sequences;  // acknowledged, and in flight at the end
    in_flight += sent - st.acked_sequences;
    acked += st.acked_sequences;
    stored += s.sequences();
    if (s.sequences() < st.acked_sequences) r.lost += st.acked_sequences - s.sequences();
    if (s.sequences() > sent) {
      r.repeated += s.sequences() - sent;
      std::fprintf(stderr, "oldex-loadgen: verify %s: %llu stored, only %llu sent\n",
                   st.session.c_str(), static_cast<unsigned long long>(s.sequences()),
                   static_cast<unsigned long long>(sent));
    }
  }
  std::printf(
      "verify: %zu sessions, %llu sequences acknowledged, %llu in flight at the end, %llu stored, "
      "%llu lost, %llu trained twice\n",
      streams.size(), static_cast<unsigned long long>(acked),
      static_cast<unsigned long long>(in_flight), static_cast<unsigned long long>(stored),
      static_cast<unsigned long long>(r.lost), static_cast<unsigned long long>(r.repeated));
  return r;
}

// OpenLoopCalls makes one unary method's calls open loop: call k is due at start + k / rate
// whether or not the earlier ones have answered, and its latency counts from when it was due.
// A server that stalls then shows in the percentiles instead of slowing the calls down (no
// coordinated omission, which a closed-loop client waiting for each answer suffers).  The calls
// go round-robin over connections of their own, as serialized messages (a generic stub: the
// answer is timed, not parsed).  Answers are taken from a completion queue of its own by one
// thread, not on gRPC's callback threads, which the streams keep busy: an answer is timed when
// it arrives, not when a callback thread gets round to it.
class OpenLoopCalls {
 public:
  struct Options {
    std::string name;    // for the summary and errors: "classify"
    std::string method;  // "/oldex.v1.Learner/Classify"
    double rate = 0;     // calls/s
    int connections = 1;
    // A status code that is a right answer here, counted apart and not as an error (e.g.
    // FAILED_PRECONDITION for a Classify query no context serves); OK if none.
    grpc::StatusCode expected = grpc::StatusCode::OK;
    std::string expected_name;  // printed with its count
  };
  // `ready` says whether calls can start (polled every 10 ms); `request` writes the next
  // call's serialized request.
  OpenLoopCalls(const Flags& f, Options o, std::function<bool()> ready,
                std::function<std::string(std::mt19937&)> request)
      : f_(f), o_(std::move(o)), ready_(std::move(ready)), request_(std::move(request)) {
    for (int i = 0; i < o_.connections; ++i) {
      stubs_.push_back(
          std::make_unique<grpc::GenericStub>(Channel(f, o_.name + "-" + std::to_string(i))));
    }
    completer_ = std::thread([this] { Complete(); });
  }
  ~OpenLoopCalls() { StopCompleting(); }

  // Run issues the calls from when `ready` until `end`, then waits for every answer (each call
  // has a deadline, so this ends); prints the first errors.
  void Run(Clock::time_point end) {
    while (!ready_() && Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::mt19937 rng(1);
    const auto start = Clock::now();
    for (std::uint64_t k = 0;; ++k) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(static_cast<double>(k) / o_.rate));
      if (due >= end) {
        issued_ = k;
        seconds_ = std::chrono::duration<double>(due - start).count();
        break;
      }
      std::this_thread::sleep_until(due);
      std::unique_lock lock(mu_);
      // Bounded memory if the server stops answering; the wait counts in the latencies.
      cv_.wait(lock, [&] { return in_flight_ < kMaxInFlight; });
      ++in_flight_;
      lock.unlock();
      Issue(*stubs_[k % stubs_.size()], due, end, rng);
    }
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return in_flight_ == 0; });
    }
    StopCompleting();
    for (const grpc::Status& st : shown_) {
      std::fprintf(stderr, "oldex-loadgen: %s: code %d: %s\n", o_.name.c_str(),
                   static_cast<int>(st.error_code()),
                   oldex::net::ExplainFailure(f_.server, f_.security, st).c_str());
    }
  }

  // Summary (after Run): what was issued and answered, and the latency percentiles.
  std::string Summary() {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "%s: %llu ok of %llu issued open loop over %.1f s (%.0f/s), errors %llu, "
                  "unavailable %llu",
                  o_.name.c_str(), static_cast<unsigned long long>(ok_.load()),
                  static_cast<unsigned long long>(issued_), seconds_,
                  seconds_ > 0 ? static_cast<double>(issued_) / seconds_ : 0.0,
                  static_cast<unsigned long long>(errors_.load()),
                  static_cast<unsigned long long>(unavailable_.load()));
    std::string out = buf;
    if (o_.expected != grpc::StatusCode::OK) {
      out += ", " + o_.expected_name + " " + std::to_string(expected_.load());
    }
    return out + "; latency from when each was due: " + from_due_.Summary() +
           "; from when it was sent: " + from_sent_.Summary();
  }
  std::uint64_t errors() const { return errors_; }

 private:
  static constexpr std::size_t kMaxInFlight = 10000;
  static constexpr std::size_t kErrorsShown = 5;  // the rest are only counted

  struct Call {
    grpc::ClientContext ctx;
    grpc::ByteBuffer resp;
    grpc::Status status;
    Clock::time_point due, sent;
    std::unique_ptr<grpc::ClientAsyncResponseReader<grpc::ByteBuffer>> reader;
  };

  void Issue(grpc::GenericStub& stub, Clock::time_point due, Clock::time_point end,
             std::mt19937& rng) {
    auto* call = new Call;  // the completion thread deletes it
    call->due = due;
    const std::string bytes = request_(rng);
    grpc::Slice slice(bytes);
    const grpc::ByteBuffer req(&slice, 1);
    // gRPC takes deadlines on the system clock.
    call->ctx.set_deadline(std::chrono::system_clock::now() + (end - Clock::now()) +
                           std::chrono::seconds(10));
    call->reader = stub.PrepareUnaryCall(&call->ctx, o_.method, req, &cq_);
    call->sent = Clock::now();
    call->reader->StartCall();
    call->reader->Finish(&call->resp, &call->status, call);
  }

  void Complete() {
    void* tag;
    bool ok;
    while (cq_.Next(&tag, &ok)) {
      std::unique_ptr<Call> call(static_cast<Call*>(tag));
      Done(*call);
    }
  }

  // StopCompleting ends the completion thread once every call has answered.
  void StopCompleting() {
    if (!completer_.joinable()) return;
    cq_.Shutdown();
    completer_.join();
  }

  void Done(const Call& call) {
    const auto now = Clock::now();
    from_due_.Add(std::chrono::duration<double, std::micro>(now - call.due).count());
    from_sent_.Add(std::chrono::duration<double, std::micro>(now - call.sent).count());
    const grpc::Status& st = call.status;
    bool show = false;
    if (st.ok()) {
      ++ok_;
    } else if (st.error_code() == o_.expected) {
      ++expected_;
    } else if (f_.reconnect && (st.error_code() == grpc::StatusCode::UNAVAILABLE ||
                                st.error_code() == grpc::StatusCode::CANCELLED)) {
      ++unavailable_;  // the server restarting
    } else {
      show = ++errors_ <= kErrorsShown;
    }
    std::lock_guard lock(mu_);
    if (show) shown_.push_back(st);
    --in_flight_;
    cv_.notify_all();
  }

  const Flags& f_;
  const Options o_;
  const std::function<bool()> ready_;
  const std::function<std::string(std::mt19937&)> request_;
  std::vector<std::unique_ptr<grpc::GenericStub>> stubs_;
  // From when each call was due (what a caller on that schedule sees), and from when it was
  // sent (without this client's own lateness: its thread waking up late, the in-flight cap).
  Latencies from_due_, from_sent_;
  std::atomic<std::uint64_t> ok_{0}, expected_{0}, errors_{0}, unavailable_{0};

  std::mutex mu_;
  std::condition_variable cv_;
  std::size_t in_flight_ = 0;
  std::vector<grpc::Status> shown_;  // the first errors, printed at the end
  std::uint64_t issued_ = 0;
  double seconds_ = 0;
  grpc::CompletionQueue cq_;
  std::thread completer_;  // last: starts once the rest is built
};

// ClassifyCalls: Classify at --classify-rate, from when the first session has a model; each
// call asks a random session that has one, with a random sequence (labels cleared).  A sequence
// no context serves (a robot that lost a joint in the simulated data) gets FAILED_PRECONDITION:
// the server's right answer, not an error.
std::unique_ptr<OpenLoopCalls> ClassifyCalls(const Flags& f,
                                             const std::vector<oldex::v1::JointSequence>& data,
                                             const std::vector<Stream>& streams,
                                             const Totals& totals) {
  OpenLoopCalls::Options o{
      .name = "classify",
      .method = "/oldex.v1.Learner/Classify",
      .rate = f.classify_rate,
      .connections = f.classify_connections,
      .expected = grpc::StatusCode::FAILED_PRECONDITION,
      .expected_name = "FAILED_PRECONDITION (no context for the configuration)"};
  auto request = [&f, &data, &streams](std::mt19937& rng) {
    // A random stream's session, or the next one after it that has a model (there is one).
    std::size_t pick = rng() % streams.size();
    while (!streams[pick].has_model) pick = (pick + 1) % streams.size();
    oldex::v1::ClassifyRequest req;
    req.set_session(f.prefix + "-" + std::to_string(pick));
    *req.mutable_sequence() = data[rng() % data.size()];
    req.mutable_sequence()->clear_label();
    return req.SerializeAsString();
  };
  return std::make_unique<OpenLoopCalls>(
      f, o, [&totals] { return totals.first_iteration_done.load(); }, request);
}

// HealthCalls: grpc.health.v1.Health/Check (the server's overall status) at --health-rate,
// from the start.  Its handler does next to nothing, so its latency is the floor any call to
// this server has here (transport, gRPC's threads, the scheduler), to compare Classify's with.
std::unique_ptr<OpenLoopCalls> HealthCalls(const Flags& f) {
  OpenLoopCalls::Options o{.name = "health",
                           .method = "/grpc.health.v1.Health/Check",
                           .rate = f.health_rate,
                           .connections = f.classify_connections};
  // An empty HealthCheckRequest (service "") serializes to no bytes.
  return std::make_unique<OpenLoopCalls>(
      f, o, [] { return true; }, [](std::mt19937&) { return std::string(); });
}

}  // namespace

// AddFlags: every flag of oldex-loadgen.
void AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--server", f.server, "HOST:PORT")->capture_default_str();
  app.add_option("--streams", f.streams, "concurrent robot streams (one session each)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  app.add_option("--rate", f.rate, "target sequences/s over all streams (0: as fast as acked)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--duration", f.duration, "seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--batch", f.batch, "sequences per request")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  app.add_option("--connections", f.connections,
                 "TCP connections the streams share (0: one per stream, as robots on their own "
                 "hosts; 1: every stream multiplexed on one)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  app.add_option("--window", f.window,
                 "messages sent and not yet answered, per stream: requests (--rpc streamtrain) "
                 "or observations (--rpc robotlink)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--iteration-size", f.iteration_size, "sequences per iteration and session")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--classify-rate", f.classify_rate, "Classify calls/s (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--health-rate", f.health_rate,
                 "grpc.health.v1.Health/Check calls/s (0: none), on connections of their own: "
                 "the latency floor of any call to this server, to compare Classify's with")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--classify-connections", f.classify_connections,
                 "connections the Classify calls take turns on, and the Health calls on others "
                 "(calls are issued open loop: on schedule, whether or not earlier ones "
                 "answered)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--server-pid", f.server_pid, "report this process's RSS (same host)");
  app.add_option("--prefix", f.prefix, "session name prefix")->capture_default_str();
  app.add_option("--rpc", f.rpc,
                 "how the streams train: streamtrain (Learner.StreamTrain, --batch sequences per "
                 "request) or robotlink (RobotLink.Connect as robots: one sequence per "
                 "observation, iterations ended with Learner.Train)")
      ->check(CLI::IsMember({"streamtrain", "robotlink"}))
      ->capture_default_str();
  app.add_flag("--reconnect", f.reconnect,
               "survive server restarts: a broken stream reconnects and re-sends what was not "
               "acknowledged (the server stores it once); Classify's UNAVAILABLE is counted apart");
  app.add_flag("--verify", f.verify,
               "at the end, check that every session stored at least what was acknowledged to "
               "it and at most what was sent to it (exit 1 if any was lost or trained twice); "
               "the sessions must start empty: use a --prefix of this run's own");
  app.add_option("--progress-seconds", f.progress_seconds, "seconds between progress lines")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--tls-ca", f.security.ca_file, "PEM CA of the server's certificate: TLS");
  app.add_option("--tls-cert", f.security.cert_file, "PEM client certificate (mutual TLS)");
  app.add_option("--tls-key", f.security.key_file, "PEM private key of --tls-cert");
  app.add_option("--token-file", f.token_file, "file holding a token (default $OLDEX_TOKEN)");
}

// PrintProgress prints a line every --progress-seconds until `end`.
void PrintProgress(const Flags& f, Clock::time_point start, Clock::time_point end,
                   const Totals& totals) {
  const auto step = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(f.progress_seconds));
  for (auto next = start + step; next < end; next += step) {
    std::this_thread::sleep_until(next);
    std::fprintf(stderr,
                 "oldex-loadgen: %.0f s, %llu sequences acknowledged, %llu reconnects, "
                 "server RSS %s\n",
                 std::chrono::duration<double>(Clock::now() - start).count(),
                 static_cast<unsigned long long>(totals.acked.load()),
                 static_cast<unsigned long long>(totals.reconnects.load()),
                 Rss(f.server_pid).c_str());
  }
}

// PrintReport prints the run's figures: ingest, latencies, the unary calls, and with
// --server-pid the server's RSS and its CPU time per acknowledged sequence (/proc, from
// `cpu_before` at the start).  Returns the unary calls' errors.
std::uint64_t PrintReport(const Flags& f, double secs, const Totals& totals, Latencies& ack,
                          const std::vector<std::unique_ptr<OpenLoopCalls>>& unary,
                          std::optional<double> cpu_before) {
  std::printf("%s: streams %d, connections %d, batch %d, window %d, %.1f s\n", f.rpc.c_str(),
              f.streams, f.connections > 0 ? std::min(f.connections, f.streams) : f.streams,
              f.batch, f.window, secs);
  std::printf(
      "ingest: %llu sequences acknowledged, %.0f sequences/s, stream errors %llu, reconnects "
      "%llu\n",
      static_cast<unsigned long long>(totals.acked.load()), totals.acked / secs,
      static_cast<unsigned long long>(totals.errors.load()),
      static_cast<unsigned long long>(totals.reconnects.load()));
  std::printf("ack latency per request: %s\n", ack.Summary().c_str());
  std::uint64_t unary_errors = 0;
  for (auto& u : unary) {
    std::printf("%s\n", u->Summary().c_str());
    unary_errors += u->errors();
  }
  std::printf("server RSS: %s\n", Rss(f.server_pid).c_str());
  const std::optional<double> cpu_after = oldex::util::CpuSeconds(f.server_pid);
  if (cpu_before && cpu_after) {
    const double cpu = *cpu_after - *cpu_before;
    const double acked = static_cast<double>(totals.acked.load());
    const std::string per = acked > 0 ? absl::StrFormat("%.1f us", 1e6 * cpu / acked) : "-";
    std::printf("server CPU: %.2f s (%.2f cores), %s per acknowledged sequence\n", cpu, cpu / secs,
                per.c_str());
  } else {
    std::printf("server CPU: unknown (pass --server-pid of a server on this host)\n");
  }
  return unary_errors;
}

int main(int argc, char** argv) {
  Flags f;
  CLI::App app{"oldex-loadgen: robot streams and Classify calls against oldex-server."};
  AddFlags(app, f);
  CLI11_PARSE(app, argc, argv);
  if (auto token = oldex::net::TokenFrom(f.token_file, "OLDEX_TOKEN"); token.ok()) {
    f.security.token = *token;
  } else {
    std::fprintf(stderr, "oldex-loadgen: %s\n", std::string(token.status().message()).c_str());
    return 2;
  }
  if (f.rpc == "robotlink" && (f.batch != 1 || f.reconnect)) {
    std::fprintf(stderr,
                 "oldex-loadgen: --rpc robotlink sends one sequence per observation and does not "
                 "reconnect: --batch must be 1 and --reconnect is not available\n");
    return 2;
  }
  if (f.batch > f.iteration_size) {
    std::fprintf(stderr, "oldex-loadgen: --batch (%d) must not exceed --iteration-size (%d)\n",
                 f.batch, f.iteration_size);
    return 2;
  }

  std::vector<oldex::v1::JointSequence> data;
  for (const auto& s : oldex::experiments::Simulate({.seed = 1})) {
    data.push_back(oldex::api::ToProto(s.sequence));
  }
  Totals totals;
  Latencies ack;
  const std::optional<double> cpu_before =
      oldex::util::CpuSeconds(f.server_pid);  // before any connection
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(f.duration));
  Kicker kicker;
  std::vector<std::thread> threads;
  std::vector<Stream> streams(static_cast<std::size_t>(f.streams));
  for (int i = 0; i < f.streams; ++i) {
    threads.emplace_back([&, i] {
      Stream& st = streams[static_cast<std::size_t>(i)];
      if (f.rpc == "robotlink") {
        RunRobot(f, i, data, end, totals, ack, st);
      } else {
        RunStream(f, i, data, end, totals, ack, kicker, st);
      }
    });
  }
  std::vector<std::unique_ptr<OpenLoopCalls>> unary;
  if (f.classify_rate > 0) unary.push_back(ClassifyCalls(f, data, streams, totals));
  if (f.health_rate > 0) unary.push_back(HealthCalls(f));
  for (auto& u : unary) threads.emplace_back([&u, end] { u->Run(end); });
  std::thread progress([&] { PrintProgress(f, start, end, totals); });
  for (auto& t : threads) t.join();
  progress.join();
  const std::uint64_t unary_errors =
      PrintReport(f, std::chrono::duration<double>(Clock::now() - start).count(), totals, ack,
                  unary, cpu_before);
  const VerifyResult verified = f.verify ? Verify(f, streams) : VerifyResult{};
  return totals.errors || unary_errors || verified.lost || verified.repeated ? 1 : 0;
}
