// stream_models — what gRPC's threading models for a bidirectional stream cost the server per
// message, side by side in one run (the machine is noisy: compare within a run, not across).
//
//   stream_models [--streams 10,100] [--seconds 4] [--rounds 2] [--window 8]
//                 [--models sync,callback,async,inline,async-inline] [--pool-threads 8]
//                 [--cq-threads 2]
//
// The call is RobotLink.Connect: each stream is a connection of its own that keeps `window`
// observations (15 frames of 7 joints) in flight, and the server answers each with an Ack of
// its sequence id.  Models:
//   sync      the synchronous API: the call's own thread reads, answers and writes;
//   callback  the callback API as StreamTrain uses it (server/services/train_stream.h): the
//             read's reaction queues the message and, unless the stream's job is running
//             already, starts one on a TrainingPool thread, which answers everything queued and
//             starts the writes — what a stream must do when its work blocks (training waits
//             for its commit);
//   async     the completion-queue API: --cq-threads threads of ours wait on the queues and
//             run what completed; the answering as in `callback`, on the pool;
//   inline, async-inline
//             `callback` and `async` answering where the read completed, without the hand-off
//             to the pool: what the hand-off costs (not a choice for work that blocks).
// The server is this program re-executed with --serve MODEL, so /proc/PID/stat counts its CPU
// alone.  For every round, stream count and model (interleaved, so that a slow phase of the
// machine hits all models alike), a fresh server is started, the streams run one second
// unmeasured and then `seconds` measured.  Prints a line per measurement and, per stream count,
// each model's median CPU per message relative to `sync`'s.  Exits 1 when a stream fails.
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "common/util/process_cpu.h"
#include "oldex/v1/robot_link.grpc.pb.h"
#include "server/sessions/training_pool.h"

extern char** environ;

namespace {

using oldex::server::TrainingPool;
using oldex::v1::RobotMessage;
using oldex::v1::ServerCommand;
using Clock = std::chrono::steady_clock;

ServerCommand AckOf(const RobotMessage& m) {
  ServerCommand ack;
  ack.mutable_ack()->set_sequence_id(m.observation().sequence_id());
  return ack;
}

// ---- the server's models

class SyncLink final : public oldex::v1::RobotLink::Service {
 public:
  grpc::Status Connect(grpc::ServerContext*,
                       grpc::ServerReaderWriter<ServerCommand, RobotMessage>* stream) override {
    RobotMessage m;
    while (stream->Read(&m)) {
      if (!stream->Write(AckOf(m))) break;
    }
    return grpc::Status::OK;
  }
};

// Answering: what the callback and the completion-queue models do with what a stream reads:
// answer it (on the pool, one job per stream at a time taking everything read so far, as
// StreamTrain does; or inline without a pool), queue the answers and write them in order, one
// write in flight; finish once the client has sent everything and every answer is written (or a
// write failed).  A model says how to start a write and how to finish.
class Answering {
 public:
  virtual ~Answering() = default;

 protected:
  explicit Answering(TrainingPool* pool) : pool_(pool) {}
  // StartWriting starts writing `answer` (which stays put until Written); called under mu_.
  virtual void StartWriting(const ServerCommand& answer) = 0;
  // StartFinishing ends the call; called once, without mu_, as the last touch of the object.
  virtual void StartFinishing() = 0;

  void Read(const RobotMessage& m) {
    std::unique_lock lock(mu_);
    if (pool_ == nullptr) {
      QueueLocked(AckOf(m));
      return;
    }
    taken_.push_back(m);
    if (!working_) {
      working_ = true;
      pool_->Run([this] { Work(); });
    }
  }
  void ReadsDone() {
    std::unique_lock lock(mu_);
    reading_ = false;
    FinishIfDone(lock);
  }
  void Written(bool ok) {
    std::unique_lock lock(mu_);
    writing_ = false;
    writes_.pop_front();
    if (!ok) broken_ = true;
    if (broken_) writes_.clear();
    WriteLocked();
    FinishIfDone(lock);
  }

 private:
  void Work() {
    std::unique_lock lock(mu_);
    while (!taken_.empty()) {
      std::deque<RobotMessage> batch;
      batch.swap(taken_);
      lock.unlock();
      std::vector<ServerCommand> acks;
      for (const RobotMessage& m : batch) acks.push_back(AckOf(m));
      lock.lock();
      for (ServerCommand& a : acks) QueueLocked(std::move(a));
    }
    working_ = false;
    FinishIfDone(lock);
  }
  void QueueLocked(ServerCommand ack) {
    if (broken_) return;
    writes_.push_back(std::move(ack));
    WriteLocked();
  }
  void WriteLocked() {
    if (writing_ || writes_.empty()) return;
    writing_ = true;
    StartWriting(writes_.front());
  }
  void FinishIfDone(std::unique_lock<std::mutex>& lock) {
    if (finished_ || reading_ || working_ || writing_ || !writes_.empty()) return;
    finished_ = true;
    lock.unlock();
    StartFinishing();
  }

  TrainingPool* const pool_;
  std::mutex mu_;
  std::deque<RobotMessage> taken_;  // read, for the pool's job
  std::deque<ServerCommand> writes_;
  bool reading_ = true, working_ = false, writing_ = false, broken_ = false, finished_ = false;
};

// The callback API: gRPC runs the reactions on its own threads.
class LinkReactor final : public grpc::ServerBidiReactor<RobotMessage, ServerCommand>,
                          public Answering {
 public:
  explicit LinkReactor(TrainingPool* pool) : Answering(pool) { StartRead(&in_); }
  void OnReadDone(bool ok) override {
    if (!ok) return ReadsDone();
    Read(in_);
    StartRead(&in_);
  }
  void OnWriteDone(bool ok) override { Written(ok); }
  void OnDone() override { delete this; }

 private:
  void StartWriting(const ServerCommand& answer) override { StartWrite(&answer); }
  void StartFinishing() override { Finish(grpc::Status::OK); }
  RobotMessage in_;  // only the read in flight touches it
};

class CallbackLink final : public oldex::v1::RobotLink::CallbackService {
 public:
  explicit CallbackLink(TrainingPool* pool) : pool_(pool) {}
  grpc::ServerBidiReactor<RobotMessage, ServerCommand>* Connect(
      grpc::CallbackServerContext*) override {
    return new LinkReactor(pool_);
  }

 private:
  TrainingPool* const pool_;
};

// The completion-queue API: our own threads wait on the queues and run what completed.  Each
// call is accepted on one queue; its tags are its operations.
class AsyncCall final : public Answering {
 public:
  enum class Op { kAccepted, kRead, kWrite, kFinished };
  struct Tag {
    AsyncCall* call;
    Op op;
  };

  // Asks for the next call on `cq`; the object lives until that call has finished.
  AsyncCall(oldex::v1::RobotLink::AsyncService& service, grpc::ServerCompletionQueue& cq,
            TrainingPool* pool)
      : Answering(pool), service_(service), cq_(cq), pool_(pool), stream_(&context_) {
    service_.RequestConnect(&context_, &stream_, &cq_, &cq_, &accepted_);
  }

  // Proceed: the operation `op` of this call completed (ok false: it failed, or the queue is
  // shutting down).
  void Proceed(Op op, bool ok) {
    switch (op) {
      case Op::kAccepted:
        if (!ok) {  // shutting down: no call came
          delete this;
          return;
        }
        new AsyncCall(service_, cq_, pool_);  // the next call on this queue
        stream_.Read(&in_, &read_);
        return;
      case Op::kRead:
        if (!ok) return ReadsDone();
        Read(in_);
        stream_.Read(&in_, &read_);
        return;
      case Op::kWrite:
        return Written(ok);
      case Op::kFinished:
        delete this;
        return;
    }
  }

 private:
  void StartWriting(const ServerCommand& answer) override { stream_.Write(answer, &write_); }
  void StartFinishing() override { stream_.Finish(grpc::Status::OK, &finished_); }

  oldex::v1::RobotLink::AsyncService& service_;
  grpc::ServerCompletionQueue& cq_;
  TrainingPool* const pool_;
  grpc::ServerContext context_;
  grpc::ServerAsyncReaderWriter<ServerCommand, RobotMessage> stream_;
  RobotMessage in_;
  Tag accepted_{this, Op::kAccepted}, read_{this, Op::kRead}, write_{this, Op::kWrite},
      finished_{this, Op::kFinished};
};

// Serve runs the server of `model` until its standard input closes; prints "port N" first.
int Serve(const std::string& model, std::size_t pool_threads, int cq_threads) {
  std::optional<TrainingPool> pool;
  if (model == "callback" || model == "async") pool.emplace(pool_threads);
  TrainingPool* const answering = pool ? &*pool : nullptr;
  std::unique_ptr<grpc::Service> service;
  oldex::v1::RobotLink::AsyncService* async = nullptr;
  if (model == "sync") {
    service = std::make_unique<SyncLink>();
  } else if (model == "callback" || model == "inline") {
    service = std::make_unique<CallbackLink>(answering);
  } else if (model == "async" || model == "async-inline") {
    service = std::make_unique<oldex::v1::RobotLink::AsyncService>();
    async = static_cast<oldex::v1::RobotLink::AsyncService*>(service.get());
  } else {
    std::fprintf(stderr, "stream_models: unknown model '%s'\n", model.c_str());
    return 2;
  }
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(service.get());
  std::vector<std::unique_ptr<grpc::ServerCompletionQueue>> queues;
  for (int i = 0; async != nullptr && i < cq_threads; ++i) {
    queues.push_back(builder.AddCompletionQueue());
  }
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    std::fprintf(stderr, "stream_models: the %s server did not start\n", model.c_str());
    return 1;
  }
  std::vector<std::thread> pollers;
  for (auto& cq : queues) {
    new AsyncCall(*async, *cq, answering);
    pollers.emplace_back([q = cq.get()] {
      void* tag = nullptr;
      bool ok = false;
      while (q->Next(&tag, &ok)) {
        auto* t = static_cast<AsyncCall::Tag*>(tag);
        t->call->Proceed(t->op, ok);
      }
    });
  }
  std::printf("port %d\n", port);
  std::fflush(stdout);
  char c;
  while (read(STDIN_FILENO, &c, 1) > 0) {
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  for (auto& cq : queues) cq->Shutdown();
  for (std::thread& t : pollers) t.join();
  return 0;
}

// ---- the client

// ServerProcess: this program re-executed with --serve; closing its stdin stops it.
class ServerProcess {
 public:
  // `args`: the server's arguments after the program's name.
  static std::optional<ServerProcess> Start(const std::string& self,
                                            const std::vector<std::string>& args) {
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) return std::nullopt;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, in[1]);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    std::vector<char*> argv = {const_cast<char*>(self.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ServerProcess p;
    const int spawned = posix_spawn(&p.pid_, self.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(in[0]);
    close(out[1]);
    p.stdin_ = in[1];
    std::string line;
    char c;
    while (spawned == 0 && read(out[0], &c, 1) == 1 && c != '\n') line += c;
    close(out[0]);
    if (spawned != 0 || std::sscanf(line.c_str(), "port %d", &p.port_) != 1) {
      p.Stop();
      return std::nullopt;
    }
    return p;
  }
  int pid() const { return pid_; }
  int port() const { return port_; }
  void Stop() {
    if (stdin_ >= 0) close(stdin_);
    stdin_ = -1;
    if (pid_ > 0) waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int stdin_ = -1;
  int port_ = 0;
};

RobotMessage Observation() {
  RobotMessage m;
  oldex::v1::JointSequence* s = m.mutable_observation();
  s->set_robot_id("r1");
  s->set_label("wave");
  for (int j = 2; j <= 8; ++j) s->add_joint_names("theta" + std::to_string(j));
  for (int f = 0; f < 15; ++f) {
    oldex::v1::Frame* frame = s->add_frames();
    for (int j = 0; j < 7; ++j) frame->add_positions_deg(10.0 * j + 0.25 * f);
  }
  return m;
}

struct Load {
  std::atomic<std::uint64_t> answered{0};
  std::atomic<int> failed{0};
  std::atomic<bool> stop{false};
};

// RunStream: one connection that keeps `window` observations in flight until load.stop.
void RunStream(int port, int index, int window, Load& load) {
  grpc::ChannelArguments args;
  args.SetString("stream_models.connection", std::to_string(index));  // a connection each
  auto channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                           grpc::InsecureChannelCredentials(), args);
  oldex::v1::RobotLink::Stub stub(channel);
  grpc::ClientContext context;
  auto stream = stub.Connect(&context);
  RobotMessage m = Observation();
  std::uint64_t next = 1;
  bool ok = true;
  for (int i = 0; i < window && ok; ++i) {
    m.mutable_observation()->set_sequence_id(next++);
    ok = stream->Write(m);
  }
  ServerCommand answer;
  while (ok && !load.stop.load(std::memory_order_relaxed)) {
    ok = stream->Read(&answer);
    if (!ok) break;
    load.answered.fetch_add(1, std::memory_order_relaxed);
    m.mutable_observation()->set_sequence_id(next++);
    ok = stream->Write(m);
  }
  if (ok) stream->WritesDone();
  while (ok && stream->Read(&answer)) {
  }
  const grpc::Status status = stream->Finish();
  if (!ok || !status.ok()) {
    load.failed.fetch_add(1);
    std::fprintf(stderr, "stream_models: stream %d failed: %s\n", index,
                 status.error_message().c_str());
  }
}

struct Measurement {
  double per_second = 0, cores = 0, us_per_message = 0;
};

std::optional<Measurement> Measure(const std::string& self, const std::string& model, int streams,
                                   int window, double seconds,
                                   const std::vector<std::string>& server_args) {
  std::vector<std::string> args = {"--serve", model};
  args.insert(args.end(), server_args.begin(), server_args.end());
  auto server = ServerProcess::Start(self, args);
  if (!server) {
    std::fprintf(stderr, "stream_models: could not start the %s server\n", model.c_str());
    return std::nullopt;
  }
  Load load;
  std::vector<std::thread> clients;
  for (int i = 0; i < streams; ++i) {
    clients.emplace_back(RunStream, server->port(), i, window, std::ref(load));
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));  // connections up, caches warm
  const std::optional<double> cpu0 = oldex::util::CpuSeconds(server->pid());
  const std::uint64_t n0 = load.answered.load();
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const std::optional<double> cpu1 = oldex::util::CpuSeconds(server->pid());
  const std::uint64_t n1 = load.answered.load();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  load.stop = true;
  for (std::thread& t : clients) t.join();
  server->Stop();
  if (!cpu0 || !cpu1 || load.failed > 0 || n1 == n0) {
    std::fprintf(stderr, "stream_models: the %s run at %d streams failed\n", model.c_str(),
                 streams);
    return std::nullopt;
  }
  const double messages = static_cast<double>(n1 - n0);
  return Measurement{.per_second = messages / wall,
                     .cores = (*cpu1 - *cpu0) / wall,
                     .us_per_message = (*cpu1 - *cpu0) * 1e6 / messages};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "stream_models: the server's CPU per message of gRPC's threading models for a "
      "bidirectional stream, side by side in one run");
  std::vector<int> streams = {10, 100};
  std::vector<std::string> models = {"sync", "callback", "async", "inline", "async-inline"};
  double seconds = 4;
  int rounds = 2, window = 8;
  std::size_t pool_threads = 8;
  int cq_threads = 2;
  std::string serve;
  app.add_option("--streams", streams, "stream counts to measure (a connection each)")
      ->delimiter(',')
      ->check(CLI::Range(1, 1000));
  app.add_option("--models", models,
                 "models to measure: sync, callback, async, inline, async-inline")
      ->delimiter(',')
      ->check(CLI::IsMember({"sync", "callback", "async", "inline", "async-inline"}));
  app.add_option("--seconds", seconds, "measured seconds per run (after one unmeasured)")
      ->check(CLI::Range(0.5, 600.0));
  app.add_option("--rounds", rounds, "runs of every model and stream count, interleaved")
      ->check(CLI::Range(1, 20));
  app.add_option("--window", window, "observations each stream keeps in flight")
      ->check(CLI::Range(1, 1024));
  app.add_option("--pool-threads", pool_threads,
                 "TrainingPool threads of the callback and async models")
      ->check(CLI::Range(1, 256));
  app.add_option("--cq-threads", cq_threads,
                 "completion queues (a thread each) of the async models")
      ->check(CLI::Range(1, 64));
  app.add_option("--serve", serve, "run as the server of one model (internal)")->group("");
  CLI11_PARSE(app, argc, argv);
  if (!serve.empty()) return Serve(serve, pool_threads, cq_threads);
  const std::vector<std::string> server_args = {"--pool-threads", std::to_string(pool_threads),
                                                "--cq-threads", std::to_string(cq_threads)};

  signal(SIGPIPE, SIG_IGN);  // a server that died shows as a failed run, not a killed client
  const std::string self = "/proc/self/exe";
  std::printf("%-12s %7s %5s %12s %7s %10s\n", "model", "streams", "round", "messages/s", "cores",
              "us/message");
  std::map<std::pair<int, std::string>, std::vector<double>> costs;
  for (int round = 1; round <= rounds; ++round) {
    for (int n : streams) {
      for (const std::string& model : models) {
        const auto m = Measure(self, model, n, window, seconds, server_args);
        if (!m) return 1;
        std::printf("%-12s %7d %5d %12.0f %7.2f %10.1f\n", model.c_str(), n, round, m->per_second,
                    m->cores, m->us_per_message);
        std::fflush(stdout);
        costs[{n, model}].push_back(m->us_per_message);
      }
    }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 == 1 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
  };
  std::printf("\nmedian server CPU per message (relative to sync, when measured):\n");
  for (int n : streams) {
    std::printf("  %4d streams:", n);
    const auto sync = costs.find({n, "sync"});
    for (const std::string& model : models) {
      const double us = median(costs[{n, model}]);
      std::printf("  %s %.1f us", model.c_str(), us);
      if (sync != costs.end() && model != "sync")
        std::printf(" (%.2fx)", us / median(sync->second));
    }
    std::printf("\n");
  }
  return 0;
}
