// session.h — one learning lineage (docs/architecture.md#session): its configuration, its OLDEX
// state and library of context models, and an immutable snapshot of those models for
// classification.
//
// Training is serialised per session, in arrival order: validate everything, make it durable
// (Store::Append), then apply it to OLDEX and publish a new snapshot.  The log order is the
// order applied, so replaying the log (Replay) rebuilds the same state.  Classify reads the
// published snapshot and never waits for training.
//
// Checkpoints: once `checkpoint_every` sequences and at least as many log bytes as the last
// checkpoint's size have been stored since it (so checkpoints never write more than the log
// does), and on WriteCheckpoint(), the session stores its whole derived state with the log
// position it is valid after; a restart restores it (Restore) and replays only the log's tail.  ITI
// rebuilds each model in batch from its instances, which gives the incrementally grown tree
// (common/context/state.h), so the trees are identical either way.  A checkpoint is derived data:
// one that cannot be read is ignored.
//
// Thread safety: all methods may be called from any thread.
#pragma once

#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/context/delimiter.h"
#include "oldex/v1/admin.pb.h"
#include "oldex/v1/learner.pb.h"
#include "server/sessions/convert.h"
#include "server/store/store.h"

namespace oldex::server {

// ContextModel: one context as classification sees it.
struct ContextModel {
  context::ContextInfo info;              // the context; its tree is below
  std::shared_ptr<const iti::Tree> tree;  // its final tree, or the current one
  // Each node's test as Tree::DescribeTest renders it ("" at a leaf): rendered once per tree,
  // for Classify's path, instead of on every call.
  std::shared_ptr<const std::vector<std::string>> tests;
};

// Models: every context and which one serves each configuration.  They change only when an
// iteration ends, so snapshots between iteration ends share them.
struct Models {
  std::vector<ContextModel> contexts;
  std::map<context::Configuration, int> by_configuration;  // the context serving each
  context::Frames frames;  // what a sequence is compensated along (Delimiter::frames())
};

// Snapshot: the session's models after some iteration end.  Immutable once published.
struct Snapshot {
  int iterations_ended = 0;
  std::uint64_t sequences = 0;  // trained (duplicates not counted)
  int current_context = -1;
  std::shared_ptr<const Models> models = std::make_shared<const Models>();  // never null
};

class Session {
 public:
  // checkpoint_every: trained sequences between checkpoints; 0 = only on WriteCheckpoint().
  Session(StoredSession stored, v1::SessionConfig config, Limits limits,
          std::uint64_t checkpoint_every = 0);

  std::int64_t id() const { return stored_.id; }
  const std::string& name() const { return stored_.name; }
  const v1::SessionConfig& config() const { return config_; }
  std::int64_t created_unix_ms() const { return stored_.created_unix_ms; }

  // Train: the whole request is validated first (INVALID_ARGUMENT, FAILED_PRECONDITION for an
  // iteration end out of order) and nothing is kept if it fails; then it is stored, then
  // applied.  A store failure leaves OLDEX untouched.
  absl::StatusOr<v1::TrainResponse> Train(const v1::TrainRequest& request, Store& store);

  // TrainMany trains `requests` in order and makes them durable in one transaction.  It returns
  // one result per request, up to and including the first that fails (whose error it is);
  // the requests before that one are stored and applied, those after it are not looked at.
  // RESOURCE_EXHAUSTED, nothing stored, when other calls hold more than the session's backlog
  // limit (Limits::max_session_backlog) of sequences waiting to train.
  std::vector<absl::StatusOr<v1::TrainResponse>> TrainMany(
      const std::vector<const v1::TrainRequest*>& requests, Store& store);

  // Start-up: Restore takes the state of a checkpoint (before any Replay; all or nothing:
  // INVALID_ARGUMENT for a checkpoint that does not parse or does not fit, and the session is
  // left as it was); Replay applies one record of the stored log after it; FinishReplay
  // publishes the result for classification once the whole log is in.
  absl::Status Restore(const Checkpoint& checkpoint);
  absl::Status Replay(const LogRecord& record);
  void FinishReplay();

  // WriteCheckpoint stores the session's state if anything was applied since the last one.
  absl::Status WriteCheckpoint(Store& store);

  std::shared_ptr<const Snapshot> snapshot() const;

  // Classify picks the context for the sequence's configuration, or `context` if given, or
  // with CONTEXT_CHOICE_BEST the configuration's most confident context (learner.proto).
  // NOT_FOUND for an unknown context, FAILED_PRECONDITION when no context serves the
  // configuration (or before the first iteration ends), INVALID_ARGUMENT for both a context
  // and a choice.
  absl::StatusOr<v1::ClassifyResponse> Classify(
      const v1::JointSequence& sequence, std::optional<int> context,
      v1::ContextChoice choice = v1::CONTEXT_CHOICE_UNSPECIFIED) const;

  // EventsFrom returns the events from index `from` on (events are numbered from 0 in the
  // order they happened), waiting up to `wait` for one if there is none yet.  Context events
  // are rebuilt by Replay; chain progress (PublishChain) lives only in this process.
  std::vector<v1::SessionEvent> EventsFrom(std::size_t from, std::chrono::milliseconds wait) const;
  std::size_t event_count() const;

  // PublishChain appends a chain's progress to the session's events (WatchEvents followers).
  void PublishChain(const v1::Chain& chain);

  // LastSequenceId: the highest sequence id stored for `robot_id` in this session (0 = none).
  std::uint64_t LastSequenceId(const std::string& robot_id) const;

  // Close wakes every EventsFrom waiter for good (session deleted or server stopping).
  void Close();
  bool closed() const;

 private:
  // Prepared: TrainMany's requests validated and laid out for the store, up to the first bad
  // one (whose error `failure` keeps).
  struct Prepared {
    std::vector<std::vector<behavior::JointSequence>> sequences;  // per request
    std::vector<AppendItem> items;                                // per request
    absl::Status failure;
  };
  Prepared Prepare(const std::vector<const v1::TrainRequest*>& requests) const;
  // OrderIterationEnds keeps the requests whose iteration ends come in order (the next one, or
  // a repeat of one already ended, which is a retry and not stored again); from the first that
  // skips ahead on, they fail.  Caller holds train_mu_.
  void OrderIterationEnds(Prepared& prepared) const;
  // StoreAndApply makes the prepared requests durable in one Append, then applies the new
  // sequences and publishes; one response per request.  Caller holds train_mu_.
  std::vector<absl::StatusOr<v1::TrainResponse>> StoreAndApply(
      Prepared& prepared, const std::vector<const v1::TrainRequest*>& requests, Store& store);
  // CheckpointIfDue writes a checkpoint when checkpoint_every_ allows it; caller holds train_mu_.
  void CheckpointIfDue(Store& store);
  // Apply feeds validated sequences (and an iteration end) to OLDEX; caller holds train_mu_
  // and publishes when done.
  std::vector<context::ContextEvent> Apply(const std::vector<behavior::JointSequence>& sequences,
                                           int end_iteration);
  void Publish();
  // BuildModels makes the models of the current state; caller holds train_mu_.
  std::shared_ptr<const Models> BuildModels();
  // ChooseBest scores every context of the serving context's configuration on `example`, adds
  // the candidates and the reason to `r`, and returns the most confident context.
  static int ChooseBest(const Models& models, const context::Example& example, int serving,
                        v1::ClassifyResponse& r);
  // WriteCheckpointLocked stores the state; caller holds train_mu_.
  absl::Status WriteCheckpointLocked(Store& store);

  const StoredSession stored_;
  const v1::SessionConfig config_;
  const Limits limits_;

  std::mutex train_mu_;                  // one trainer at a time, in arrival order
  std::atomic<std::size_t> backlog_{0};  // sequences in TrainMany calls, waiting or training
  context::Delimiter oldex_;
  std::uint64_t sequences_ = 0;
  const std::uint64_t checkpoint_every_;
  std::int64_t applied_position_ = 0;     // the last log record applied
  std::int64_t checkpoint_position_ = 0;  // where the stored checkpoint is valid
  std::uint64_t sequences_at_checkpoint_ = 0;
  std::uint64_t log_bytes_since_checkpoint_ = 0;
  std::uint64_t checkpoint_bytes_ = 0;  // the last checkpoint's size
  mutable std::mutex ids_mu_;
  std::map<std::string, std::uint64_t> last_ids_;  // robot -> highest stored sequence id
  void NoteId(const std::string& robot_id, std::uint64_t sequence_id);
  // Closed contexts' served trees (tree and tests), shared between snapshots: context id ->
  // (spans, model).
  std::map<int, std::pair<std::size_t, ContextModel>> closed_trees_;
  // Contexts whose tree reached ITI's depth limit (iti::kDefaultMaxDepth), said once each.
  std::set<int> at_depth_limit_;

  mutable std::mutex snapshot_mu_;  // guards the pointer only
  std::shared_ptr<const Snapshot> snapshot_;

  mutable std::mutex events_mu_;
  mutable std::condition_variable events_cv_;
  std::vector<v1::SessionEvent> events_;
  bool closed_ = false;
};

}  // namespace oldex::server
