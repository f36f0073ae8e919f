#include "server/services/train_stream.h"

#include <algorithm>
#include <deque>
#include <optional>
#include <vector>

#include "server/services/grpc_status.h"
#include "server/services/queued_stream.h"

namespace oldex::server {

absl::Status MayTrain(const Principal& p, const v1::TrainRequest& r, const char* method) {
  if (auto a = Auth::Authorize(p, Access::kWrite, r.session(), method); !a.ok()) return a;
  for (const auto& seq : r.sequences()) {
    if (auto a = Auth::AuthorizeRobot(p, seq.robot_id(), method); !a.ok()) return a;
  }
  return absl::OkStatus();
}

// TrainStream: one StreamTrain call (queued_stream.h has its threading).
class TrainStream final : public QueuedStream<v1::TrainRequest, v1::TrainResponse> {
 public:
  TrainStream(TrainStreams& owner, grpc::CallbackServerContext& context, Principal caller)
      : QueuedStream({context, kStreamTrainMethod, owner.metrics_, owner.refusals_}, owner.pool_,
                     TrainStreams::kMaxUnanswered),
        owner_(owner),
        caller_(std::move(caller)),
        peer_(context.peer()) {}

  using QueuedStream::Start;  // REQUIRES: owner_.mu_ held, so StopAll cannot finish it first

 private:
  Clock::duration Wait(const v1::TrainRequest& r) override {
    return owner_.sessions_.rates().TryTake({peer_, caller_.token_id}, r.session(),
                                            static_cast<std::size_t>(r.sequences_size()));
  }

  std::size_t Take(const std::deque<v1::TrainRequest>& queue) override {
    return std::min(queue.size(), TrainStreams::kMaxTakenAtOnce);
  }

  // Handle trains `batch` (consecutive requests for one session together, in order) and
  // answers each request trained; the status of the first refused request ends the call.
  grpc::Status Handle(std::vector<v1::TrainRequest> batch,
                      std::vector<v1::TrainResponse>& acks) override {
    for (std::size_t i = 0; i < batch.size();) {
      std::size_t j = i;
      std::vector<const v1::TrainRequest*> group;
      while (j < batch.size() && batch[j].session() == batch[i].session()) {
        group.push_back(&batch[j++]);
      }
      for (const v1::TrainRequest* r : group) {
        if (auto a = MayTrain(caller_, *r, "StreamTrain"); !a.ok()) return ToGrpc(a);
      }
      auto session = owner_.sessions_.Get(batch[i].session());
      if (!session.ok()) return ToGrpc(session.status());
      for (auto& r : (*session)->TrainMany(group, owner_.store_)) {
        if (!r.ok()) return ToGrpc(r.status());
        owner_.metrics_.AddSequences(r->accepted(), r->duplicates());
        acks.push_back(*std::move(r));
      }
      i = j;
    }
    return grpc::Status::OK;
  }

  void Done() override { owner_.Forget(this); }

  TrainStreams& owner_;
  const Principal caller_;
  const std::string peer_;
};

TrainStreams::TrainStreams(Sessions& sessions, Store& store, Metrics& metrics, RefusalLog& refusals,
                           TrainingPool& pool)
    : sessions_(sessions), store_(store), metrics_(metrics), refusals_(refusals), pool_(pool) {}

TrainStreams::~TrainStreams() = default;

grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse>* TrainStreams::Open(
    grpc::CallbackServerContext* context, absl::StatusOr<Principal> caller) {
  std::optional<grpc::Status> refusal;
  if (!caller.ok()) refusal = ToGrpc(caller.status());
  auto* stream = new TrainStream(*this, *context, caller.ok() ? *std::move(caller) : Principal{});
  std::lock_guard lock(mu_);
  live_.insert(stream);
  if (stopping_) {
    refusal = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                           "the server is stopping: reconnect and send again");
  }
  stream->Start(refusal);
  return stream;
}

void TrainStreams::StopAll() {
  std::lock_guard lock(mu_);
  stopping_ = true;
  for (TrainStream* s : live_) {
    s->Stop(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                         "the server is stopping: reconnect and send again what was not "
                         "acknowledged (what was is stored)"));
  }
}

void TrainStreams::Forget(TrainStream* stream) {
  std::lock_guard lock(mu_);
  live_.erase(stream);
}

}  // namespace oldex::server
