// queued_stream.h — the one threading model of the server's streaming calls (StreamTrain,
// RobotLink.Connect; docs/server.md#how-a-stream-is-served has the measurements behind it).
//
// A call is a gRPC callback reactor whose reactions only move messages: a read admits the
// message (or, over its rate, holds it and reads nothing until a retry admits it) and queues
// it; the work runs on the server's TrainingPool, one job per call at a time, which takes the
// messages queued so far (as many as Take says) and hands them to Handle, then goes to the back
// of the pool's queue if more are waiting (so a busy stream cannot hold a thread the others
// need); what Handle answers is written in order, one write in flight, with whatever Send
// queued from other threads.
//
// Back-pressure, never refusal: with `max_unanswered` messages read and not yet answered (the
// queue, the job's batch and the writes due), or while a message waits for its rate, the
// stream is not read, and HTTP/2 flow control slows the client down.
//
// The call ends with the first non-OK status of Handle or Stop (after the answers due are
// written; what was queued behind is not handled: the client sends it again), CANCELLED when
// cancelled or when a write fails, or OK once the client has sent everything and all of it is
// answered.  Finishing runs on the pool, once, after the last write and before Finish.
//
// The call counts itself in the metrics, logs its end if it was refused (RefusalLog), and
// moves a redirect's owner into its trailing metadata as it finishes: the server's
// interceptors skip it (grpc_status.h, ReportsItself).
//
// Lifetime: created with new by the service's method, deleted by OnDone.  The pool must outlive
// every call.  Thread-safe: Send and Stop may be called from any thread until Finishing has
// returned.
#pragma once

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <cstddef>
#include <deque>
#include <iterator>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/services/grpc_status.h"
#include "server/services/metrics.h"
#include "server/services/refusal_log.h"
#include "server/sessions/training_pool.h"

namespace oldex::server {

// StreamCall: the call a QueuedStream serves, the metrics that count it and the log of its
// end if refused.
struct StreamCall {
  grpc::CallbackServerContext& context;
  const char* method;  // kStreamTrainMethod or kRobotLinkMethod (grpc_status.h)
  Metrics& metrics;
  RefusalLog& refusals;
};

template <typename In, typename Out>
class QueuedStream : public grpc::ServerBidiReactor<In, Out> {
 public:
  using Clock = TrainingPool::Clock;

  void OnReadDone(bool ok) final {
    std::unique_lock lock(mu_);
    read_in_flight_ = false;
    if (!ok) {
      reading_ = false;  // the client has sent everything (or the call is over)
    } else if (!ended_) {
      AdmitLocked();
    }
    FinishIfDone(lock);
  }

  void OnWriteDone(bool ok) final {
    std::unique_lock lock(mu_);
    write_in_flight_ = false;
    writes_.pop_front();
    if (!ok) {
      // The client went away: what was answered stays; nothing more is written.
      EndLocked(grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
      unwritable_ = true;
      writes_.clear();
    } else {
      WriteLocked();
      ReadLocked();
    }
    FinishIfDone(lock);
  }

  void OnCancel() final {
    std::unique_lock lock(mu_);
    EndLocked(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
    unwritable_ = true;
    writes_.erase(writes_.begin() + (write_in_flight_ ? 1 : 0), writes_.end());
    FinishIfDone(lock);
  }

  void OnDone() final {
    Done();
    delete this;
  }

  // Send queues `out` behind the writes due; false once the call has ended (nothing more is
  // handled, so nothing sent now could be answered) or nothing more can be written.
  bool Send(Out out) {
    std::lock_guard lock(mu_);
    if (ended_ || unwritable_ || finished_) return false;
    writes_.push_back(std::move(out));
    WriteLocked();
    return true;
  }

  // Stop ends the call with `status` once the job in hand is done.
  void Stop(grpc::Status status) {
    std::unique_lock lock(mu_);
    EndLocked(std::move(status));
    FinishIfDone(lock);
  }

 protected:
  QueuedStream(StreamCall call, TrainingPool& pool, std::size_t max_unanswered)
      : call_(call), pool_(pool), max_unanswered_(max_unanswered) {}
  ~QueuedStream() override = default;

  // Start reads the first message, or ends the call at once with `refusal`.
  void Start(std::optional<grpc::Status> refusal) {
    std::unique_lock lock(mu_);
    if (refusal) {
      EndLocked(*std::move(refusal));
      FinishIfDone(lock);
      return;
    }
    ReadLocked();
  }

  // Wait: how long `m` must wait for its rates (zero or less: it is admitted, its tokens taken).
  // Called under the stream's lock: it must not call back into the stream.
  virtual Clock::duration Wait(const In& m) = 0;
  // Take: how many of the queued messages, from the front, the next job handles together (at
  // least 1 is taken, at most all).  Called under the stream's lock.
  virtual std::size_t Take(const std::deque<In>& queue) = 0;
  // Handle runs on the pool: handles `batch` in order and appends what to write to `answers`
  // (written in order, before the call ends if it ends now); a non-OK status ends the call.
  virtual grpc::Status Handle(std::vector<In> batch, std::vector<Out>& answers) = 0;
  // Finishing runs on the pool once the call's last write is done, before it finishes.
  virtual void Finishing(const grpc::Status&) {}
  // ReadAhead: whether more messages may be read while some are unanswered (else one at a
  // time).  Called under the stream's lock.
  virtual bool ReadAhead() const { return true; }
  // Done runs in OnDone, just before the object is deleted.
  virtual void Done() {}

 private:
  static constexpr auto kLongestPause = std::chrono::milliseconds(100);

  std::size_t UnansweredLocked() const { return queue_.size() + in_hand_ + writes_.size(); }

  // ReadLocked asks for the next message unless one is asked for, the client is done, the call
  // is ending, a message waits for its rate or too many are unanswered.
  void ReadLocked() {
    const std::size_t unanswered = UnansweredLocked();
    if (!reading_ || read_in_flight_ || paced_ || ended_ || finished_ ||
        unanswered >= max_unanswered_ || (unanswered > 0 && !ReadAhead())) {
      return;
    }
    read_in_flight_ = true;
    this->StartRead(&incoming_);
  }

  // AdmitLocked queues `incoming_` if it is within its rates, or holds it and tries again
  // shortly (reading nothing meanwhile).
  void AdmitLocked() {
    const Clock::duration wait = Wait(incoming_);
    if (wait > Clock::duration::zero()) {
      paced_ = true;  // until the retry queued here has run
      pool_.RunAfter(std::min<Clock::duration>(wait, kLongestPause), [this] {
        std::unique_lock lock(mu_);
        paced_ = false;
        if (!ended_) AdmitLocked();
        FinishIfDone(lock);
      });
      return;
    }
    queue_.push_back(std::move(incoming_));
    incoming_.Clear();
    if (!working_) {
      working_ = true;
      pool_.Run([this] { Work(); });
    }
    ReadLocked();
  }

  // Work runs on the pool: it hands one batch of what is queued to Handle and writes the
  // answers; with more queued it comes back as a new job, behind the other streams' jobs.
  void Work() {
    std::unique_lock lock(mu_);
    if (!ended_ && !queue_.empty()) {
      const std::size_t n = std::clamp<std::size_t>(Take(queue_), 1, queue_.size());
      const auto end = queue_.begin() + static_cast<std::ptrdiff_t>(n);
      std::vector<In> batch(std::make_move_iterator(queue_.begin()), std::make_move_iterator(end));
      queue_.erase(queue_.begin(), end);
      in_hand_ = n;
      lock.unlock();
      std::vector<Out> answers;
      const grpc::Status handled = Handle(std::move(batch), answers);
      lock.lock();
      in_hand_ = 0;
      if (!unwritable_) {
        for (Out& a : answers) writes_.push_back(std::move(a));
      }
      if (!handled.ok()) EndLocked(handled);
      WriteLocked();
      ReadLocked();
    }
    if (!ended_ && !queue_.empty()) {
      pool_.Run([this] { Work(); });  // working_ stays set: the call cannot finish meanwhile
      return;
    }
    working_ = false;
    FinishIfDone(lock);
  }

  void WriteLocked() {
    if (write_in_flight_ || writes_.empty() || finished_) return;
    write_in_flight_ = true;
    // More answers queued behind this one: let gRPC send them in one go.  Never on the call's
    // first write, which carries the initial metadata: gRPC fails that write
    // (OnWriteDone(false), grpc/grpc#34231), and the stream would stall.
    const bool hint = writes_.size() > 1 && wrote_;
    wrote_ = true;
    this->StartWrite(&writes_.front(),
                     hint ? grpc::WriteOptions().set_buffer_hint() : grpc::WriteOptions());
  }

  // EndLocked: nothing more is handled; the first reason is the call's status.
  void EndLocked(grpc::Status status) {
    if (!ended_) {
      ended_ = true;
      result_ = std::move(status);
    }
    queue_.clear();  // read after the end: not handled, not answered
  }

  // FinishIfDone finishes the call once nothing is in hand (no job, no write, no retry) and
  // either the call has ended and its due answers are written, or the client has sent
  // everything and all of it is answered.  Releases `lock` when it finishes.
  void FinishIfDone(std::unique_lock<std::mutex>& lock) {
    if (finished_ || working_ || write_in_flight_ || paced_ || !writes_.empty()) return;
    if (!ended_ && (reading_ || !queue_.empty())) return;
    finished_ = true;
    const grpc::Status status = ended_ ? result_ : grpc::Status::OK;
    lock.unlock();
    // On the pool: Finishing may wait (RobotLink's unregistering waits for a command being
    // written), which no reaction may.  OnDone cannot run before Finish.
    pool_.Run([this, status] {
      Finishing(status);
      call_.metrics.CountCall(call_.method, static_cast<int>(status.error_code()));
      call_.refusals.Refused(call_.method, call_.context.peer(), status);
      this->Finish(OwnerIntoTrailer(status, call_.context));
    });
  }

  const StreamCall call_;
  TrainingPool& pool_;
  const std::size_t max_unanswered_;

  std::mutex mu_;
  In incoming_;              // the read in flight fills it
  std::deque<In> queue_;     // read and admitted, not yet taken by a job
  std::size_t in_hand_ = 0;  // messages the job in hand is handling
  std::deque<Out> writes_;   // answers due; the front may be in flight
  bool reading_ = true;      // the client may send more
  bool read_in_flight_ = false;
  bool paced_ = false;    // incoming_ waits for its rate (a retry is queued on the pool)
  bool working_ = false;  // a job runs (or is queued) on the pool
  bool write_in_flight_ = false;
  bool wrote_ = false;       // a write has been started (the first carried the initial metadata)
  bool ended_ = false;       // refused, stopped or cancelled: handle nothing more
  bool unwritable_ = false;  // cancelled or a write failed: write nothing more
  bool finished_ = false;    // Finish is called (or about to be)
  grpc::Status result_;
};

}  // namespace oldex::server
