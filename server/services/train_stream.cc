#include "server/services/train_stream.h"

#include <algorithm>
#include <deque>
#include <optional>
#include <vector>

#include "server/services/grpc_status.h"
#include "spdlog/spdlog.h"

namespace oldex::server {

absl::Status MayTrain(const Principal& p, const v1::TrainRequest& r, const char* method) {
  if (auto a = Auth::Authorize(p, Access::kWrite, r.session(), method); !a.ok()) return a;
  for (const auto& seq : r.sequences()) {
    if (auto a = Auth::AuthorizeRobot(p, seq.robot_id(), method); !a.ok()) return a;
  }
  return absl::OkStatus();
}

// TrainStream: one StreamTrain call.  Every member after `peer_` is guarded by mu_.  Whoever
// decides to finish sets finished_ under the lock and calls Finish after releasing it, as its
// last touch of the object: OnDone (which deletes it) may run as soon as Finish is called, and
// it cannot run before, since nothing else finishes the call.
class TrainStream final : public grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse> {
 public:
  TrainStream(TrainStreams& owner, Principal caller, std::string peer)
      : owner_(owner), caller_(std::move(caller)), peer_(std::move(peer)) {}

  // Start: reads the first request, or ends the call at once with `refusal`.
  // REQUIRES: owner_.mu_ is held (so that StopAll cannot finish the call before it starts).
  void Start(std::optional<grpc::Status> refusal) {
    std::unique_lock lock(mu_);
    if (refusal) {
      EndLocked(*refusal);
      FinishIfDone(lock);
      return;
    }
    ReadLocked();
  }

  void Stop() {
    std::unique_lock lock(mu_);
    EndLocked(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                           "the server is stopping: reconnect and send again what was not "
                           "acknowledged (what was is stored)"));
    FinishIfDone(lock);
  }

  void OnReadDone(bool ok) override {
    std::unique_lock lock(mu_);
    read_in_flight_ = false;
    if (!ok) {
      reading_ = false;  // the client has sent everything (or the call is over)
    } else if (!ended_) {
      AdmitLocked();
    }
    FinishIfDone(lock);
  }

  void OnWriteDone(bool ok) override {
    std::unique_lock lock(mu_);
    write_in_flight_ = false;
    writes_.pop_front();
    if (!ok) {
      // The client went away: what was acknowledged stays; nothing more is written.
      EndLocked(grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
      writes_.clear();
    } else {
      WriteLocked();
      ReadLocked();
    }
    FinishIfDone(lock);
  }

  void OnCancel() override {
    std::unique_lock lock(mu_);
    EndLocked(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
    writes_.erase(writes_.begin() + (write_in_flight_ ? 1 : 0), writes_.end());
    FinishIfDone(lock);
  }

  void OnDone() override {
    owner_.Forget(this);
    delete this;
  }

 private:
  static constexpr auto kLongestPause = std::chrono::milliseconds(100);

  std::size_t UnansweredLocked() const { return queue_.size() + training_now_ + writes_.size(); }

  // ReadLocked asks for the next request unless one is asked for, the client is done, the
  // call is ending, the rate holds one back or too many are unanswered.
  void ReadLocked() {
    if (!reading_ || read_in_flight_ || paced_ || ended_ || finished_ ||
        UnansweredLocked() >= TrainStreams::kMaxUnanswered) {
      return;
    }
    read_in_flight_ = true;
    StartRead(&incoming_);
  }

  // AdmitLocked queues `incoming_` if its connection and session are within their rates, or
  // holds it and tries again shortly (reading nothing meanwhile).
  void AdmitLocked() {
    const auto wait = owner_.sessions_.rates().TryTake(
        peer_, incoming_.session(), static_cast<std::size_t>(incoming_.sequences_size()));
    if (wait > TrainingPool::Clock::duration::zero()) {
      paced_ = true;  // until the retry queued here has run
      owner_.pool_.RunAfter(std::min<TrainingPool::Clock::duration>(wait, kLongestPause), [this] {
        std::unique_lock lock(mu_);
        paced_ = false;
        if (!ended_) AdmitLocked();
        FinishIfDone(lock);
      });
      return;
    }
    queue_.push_back(std::move(incoming_));
    incoming_.Clear();
    if (!training_) {
      training_ = true;
      owner_.pool_.Run([this] { Train(); });
    }
    ReadLocked();
  }

  void WriteLocked() {
    if (write_in_flight_ || writes_.empty() || finished_) return;
    write_in_flight_ = true;
    // More acknowledgements queued behind this one: let gRPC send them in one go.  Never on
    // the call's first write, which carries the initial metadata: gRPC fails that write
    // (OnWriteDone(false), grpc/grpc#34231), and the stream would stall.
    const bool hint = writes_.size() > 1 && wrote_;
    wrote_ = true;
    StartWrite(&writes_.front(),
               hint ? grpc::WriteOptions().set_buffer_hint() : grpc::WriteOptions());
  }

  // EndLocked: no more training; the first reason is the call's status.
  void EndLocked(grpc::Status status) {
    if (!ended_) {
      ended_ = true;
      result_ = std::move(status);
    }
    queue_.clear();  // read after the end: not trained, not acknowledged
  }

  // FinishIfDone finishes the call once nothing is in hand: no training job, no write, no retry,
  // and either the call has ended and its due acknowledgements are written, or the client has
  // sent everything and all of it is acknowledged.  Releases `lock` when it finishes.
  void FinishIfDone(std::unique_lock<std::mutex>& lock) {
    if (finished_ || training_ || write_in_flight_ || paced_ || !writes_.empty()) return;
    if (!ended_ && (reading_ || !queue_.empty())) return;
    finished_ = true;
    const grpc::Status status = ended_ ? result_ : grpc::Status::OK;
    lock.unlock();
    Finish(status);
  }

  // Train runs on the pool: it takes what is queued, trains it, queues the acknowledgements,
  // and goes on until the queue is empty or the call has ended.
  void Train() {
    for (;;) {
      std::vector<v1::TrainRequest> batch;
      {
        std::unique_lock lock(mu_);
        training_now_ = 0;
        if (ended_ || queue_.empty()) {
          training_ = false;
          FinishIfDone(lock);
          return;
        }
        while (!queue_.empty() && batch.size() < TrainStreams::kMaxTakenAtOnce) {
          batch.push_back(std::move(queue_.front()));
          queue_.pop_front();
        }
        training_now_ = batch.size();
      }
      std::vector<v1::TrainResponse> acks;
      const grpc::Status refused = TrainBatch(batch, acks);
      std::unique_lock lock(mu_);
      for (v1::TrainResponse& a : acks) writes_.push_back(std::move(a));
      if (!refused.ok()) EndLocked(refused);
      training_now_ = 0;
      WriteLocked();
      ReadLocked();
    }
  }

  // TrainBatch trains `batch` (consecutive requests for one session together, in order) and
  // appends an acknowledgement per request trained; the status of the first refused request.
  grpc::Status TrainBatch(const std::vector<v1::TrainRequest>& batch,
                          std::vector<v1::TrainResponse>& acks) {
    for (std::size_t i = 0; i < batch.size();) {
      std::size_t j = i;
      std::vector<const v1::TrainRequest*> group;
      while (j < batch.size() && batch[j].session() == batch[i].session()) {
        group.push_back(&batch[j++]);
      }
      for (const v1::TrainRequest* r : group) {
        if (auto a = MayTrain(caller_, *r, "StreamTrain"); !a.ok()) {
          spdlog::warn("StreamTrain from {} refused: {}", peer_, std::string(a.message()));
          return ToGrpc(a);
        }
      }
      auto session = owner_.sessions_.Get(batch[i].session());
      if (!session.ok()) return ToGrpc(session.status());
      for (auto& r : (*session)->TrainMany(group, owner_.store_)) {
        if (!r.ok()) {
          spdlog::warn("StreamTrain from {}: request rejected: {}", peer_, r.status().ToString());
          return ToGrpc(r.status());
        }
        owner_.metrics_.AddSequences(r->accepted(), r->duplicates());
        acks.push_back(*std::move(r));
      }
      i = j;
    }
    return grpc::Status::OK;
  }

  TrainStreams& owner_;
  const Principal caller_;
  const std::string peer_;

  std::mutex mu_;
  v1::TrainRequest incoming_;             // the read in flight fills it
  std::deque<v1::TrainRequest> queue_;    // read and admitted, not yet taken by a job
  std::size_t training_now_ = 0;          // requests the job in hand is training
  std::deque<v1::TrainResponse> writes_;  // acknowledgements due; the front may be in flight
  bool reading_ = true;                   // the client may send more
  bool read_in_flight_ = false;
  bool paced_ = false;     // incoming_ waits for its rate (a retry is queued on the pool)
  bool training_ = false;  // a job runs (or is queued) on the pool
  bool write_in_flight_ = false;
  bool wrote_ = false;     // a write has been started (the first carried the initial metadata)
  bool ended_ = false;     // refused, stopped or cancelled: train nothing more
  bool finished_ = false;  // Finish is called (or about to be)
  grpc::Status result_;
};

TrainStreams::TrainStreams(Sessions& sessions, Store& store, Metrics& metrics, std::size_t threads)
    : sessions_(sessions), store_(store), metrics_(metrics), pool_(threads) {}

TrainStreams::~TrainStreams() = default;

grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse>* TrainStreams::Open(
    grpc::CallbackServerContext* context, absl::StatusOr<Principal> caller) {
  std::optional<grpc::Status> refusal;
  if (!caller.ok()) refusal = ToGrpc(caller.status());
  auto* stream =
      new TrainStream(*this, caller.ok() ? *std::move(caller) : Principal{}, context->peer());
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
  for (TrainStream* s : live_) s->Stop();
}

void TrainStreams::Forget(TrainStream* stream) {
  std::lock_guard lock(mu_);
  live_.erase(stream);
}

}  // namespace oldex::server
