#include "server/learner_service.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "server/grpc_status.h"
#include "server/thread_priority.h"
#include "spdlog/spdlog.h"

namespace oldex::server {
namespace {

// MayTrain: `p` may train `r`: write to its session and, with a robot token, only sequences of
// its own robot.
absl::Status MayTrain(const Principal& p, const v1::TrainRequest& r, const char* method) {
  if (auto a = Auth::Authorize(p, Access::kWrite, r.session(), method); !a.ok()) return a;
  for (const auto& seq : r.sequences()) {
    if (auto a = Auth::AuthorizeRobot(p, seq.robot_id(), method); !a.ok()) return a;
  }
  return absl::OkStatus();
}

}  // namespace

v1::Session SessionMessage(const Session& s) {
  const auto snap = s.snapshot();
  v1::Session m;
  m.set_name(s.name());
  *m.mutable_config() = s.config();
  m.set_iterations_ended(snap->iterations_ended);
  m.set_sequences(snap->sequences);
  m.set_contexts(static_cast<std::uint32_t>(snap->models->contexts.size()));
  m.set_current_context(snap->current_context);
  m.set_created_unix_ms(s.created_unix_ms());
  return m;
}

grpc::Status LearnerService::CreateSession(grpc::ServerContext* context,
                                           const v1::CreateSessionRequest* request,
                                           v1::Session* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->name(), "CreateSession"); !a.ok()) {
    return ToGrpc(a);
  }
  auto s = sessions_.Create(request->name(), request->config());
  if (!s.ok()) return ToGrpc(s.status());
  metrics_.SetSessions(sessions_.List().size());
  *response = SessionMessage(**s);
  return grpc::Status::OK;
}

grpc::Status LearnerService::Train(grpc::ServerContext* context, const v1::TrainRequest* request,
                                   v1::TrainResponse* response) {
  if (!state_.ready) return NotReady();
  auto caller = auth_.Identify(*context);
  if (!caller.ok()) return ToGrpc(caller.status());
  if (auto a = MayTrain(*caller, *request, "Train"); !a.ok()) {
    spdlog::warn("call from {} refused: {}", context->peer(), std::string(a.message()));
    return ToGrpc(a);
  }
  if (auto r = sessions_.rates().Admit(context->peer(), request->session(),
                                       static_cast<std::size_t>(request->sequences_size()));
      !r.ok()) {
    return ToGrpc(r);
  }
  LowerForIngest();
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  auto r = (*s)->Train(*request, store_);
  if (!r.ok()) return ToGrpc(r.status());
  metrics_.AddSequences(r->accepted(), r->duplicates());
  *response = *std::move(r);
  return grpc::Status::OK;
}

grpc::Status LearnerService::StreamTrain(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::TrainResponse, v1::TrainRequest>* stream) {
  if (!state_.ready) return NotReady();
  auto caller = auth_.Identify(*context);
  if (!caller.ok()) return ToGrpc(caller.status());
  LowerForIngest();
  return StreamTrainImpl(*caller, context, stream);
}

grpc::Status LearnerService::StreamTrainImpl(
    const Principal& caller, grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::TrainResponse, v1::TrainRequest>* stream) {
  // A reader thread keeps taking requests while earlier ones commit, so a client that
  // pipelines gets many requests into one transaction (and one sync).
  std::mutex mu;
  std::condition_variable cv;
  std::deque<v1::TrainRequest> queue;
  bool reading = true, accepting = true;  // the reader / the trainer is still at it
  std::thread reader([&] {
    LowerForIngest();
    v1::TrainRequest r;
    const std::string peer = context->peer();
    while (stream->Read(&r)) {
      // Back-pressure, not refusal: over its rates, or with kMaxQueued requests not yet trained,
      // the stream is not read, and flow control slows the client down.
      sessions_.rates().Pace(peer, r.session(), static_cast<std::size_t>(r.sequences_size()));
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return queue.size() < kMaxQueued || !accepting; });
      queue.push_back(std::move(r));
      r.Clear();
      cv.notify_all();
    }
    std::lock_guard lock(mu);
    reading = false;
    cv.notify_all();
  });
  grpc::Status result = grpc::Status::OK;
  bool open = true;
  while (open) {
    std::vector<v1::TrainRequest> batch;
    {
      std::unique_lock lock(mu);
      while (!cv.wait_for(lock, std::chrono::milliseconds(100),
                          [&] { return !queue.empty() || !reading || state_.stopping; })) {
      }
      if (state_.stopping) {
        // A long-lived stream would hold the drain until its deadline: end it now; the client
        // reconnects (to this server's successor) and re-sends what was not acknowledged.
        result = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                              "the server is stopping: reconnect and send again what was not "
                              "acknowledged (what was is stored)");
        break;
      }
      if (queue.empty()) break;
      while (!queue.empty() && batch.size() < kMaxPipelined) {
        batch.push_back(std::move(queue.front()));
        queue.pop_front();
      }
      cv.notify_all();  // room in the queue
    }
    // Consecutive requests for one session train together, in order.
    for (std::size_t i = 0; i < batch.size() && open;) {
      std::size_t j = i;
      std::vector<const v1::TrainRequest*> group;
      while (j < batch.size() && batch[j].session() == batch[i].session())
        group.push_back(&batch[j++]);
      for (const v1::TrainRequest* r : group) {
        if (auto a = MayTrain(caller, *r, "StreamTrain"); !a.ok()) {
          spdlog::warn("StreamTrain from {} refused: {}", context->peer(),
                       std::string(a.message()));
          result = ToGrpc(a);
          break;
        }
      }
      if (!result.ok()) break;
      auto session = sessions_.Get(batch[i].session());
      if (!session.ok()) {
        result = ToGrpc(session.status());
        break;
      }
      for (auto& r : (*session)->TrainMany(group, store_)) {
        if (!r.ok()) {
          spdlog::warn("StreamTrain from {}: request rejected: {}", context->peer(),
                       r.status().ToString());
          result = ToGrpc(r.status());
          open = false;
          break;
        }
        metrics_.AddSequences(r->accepted(), r->duplicates());
        if (!stream->Write(*r)) {  // the client went away; what was acknowledged stays
          open = false;
          break;
        }
      }
      i = j;
    }
    if (!result.ok()) break;
  }
  bool still_reading;
  {
    // A refusal should reach the client as its own status, which a cancel would replace with
    // CANCELLED: give a client that has sent everything time to half-close (what it sends
    // meanwhile is discarded, unacknowledged); one that keeps streaming is cancelled after it.
    std::unique_lock lock(mu);
    accepting = false;
    cv.notify_all();
    if (!result.ok() && !state_.stopping) {
      cv.wait_for(lock, kRefusalGrace, [&] {
        queue.clear();
        return !reading;
      });
    }
    still_reading = reading;
  }
  if (still_reading) context->TryCancel();  // we stopped first: unblock the reader
  reader.join();
  return result;
}

grpc::ServerUnaryReactor* LearnerService::Classify(grpc::CallbackServerContext* context,
                                                   const v1::ClassifyRequest* request,
                                                   v1::ClassifyResponse* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "Classify"); !a.ok()) {
    reactor->Finish(ToGrpc(a));
  } else if (auto r = sessions_.rates().Admit(context->peer(), "", 0); !r.ok()) {
    reactor->Finish(ToGrpc(r));
  } else {
    reactor->Finish(ClassifyImpl(*request, response));
  }
  return reactor;
}

grpc::Status LearnerService::ClassifyImpl(const v1::ClassifyRequest& request,
                                          v1::ClassifyResponse* response) {
  if (!state_.ready) return NotReady();
  const auto start = std::chrono::steady_clock::now();
  auto s = sessions_.Get(request.session());
  if (!s.ok()) return ToGrpc(s.status());
  auto r =
      (*s)->Classify(request.sequence(),
                     request.has_context() ? std::optional<int>(request.context()) : std::nullopt);
  metrics_.ObserveClassifySeconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (!r.ok()) return ToGrpc(r.status());
  *response = *std::move(r);
  return grpc::Status::OK;
}

}  // namespace oldex::server
