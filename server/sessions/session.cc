#include "server/sessions/session.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/context/sequence_example.h"
#include "common/iti/prune.h"
#include "common/util/status_macros.h"
#include "oldex/v1/oldex_state.pb.h"
#include "spdlog/spdlog.h"

namespace oldex::server {
namespace {

std::string Describe(const context::Configuration& c) {
  return absl::StrCat("{", absl::StrJoin(c, ", "), "}");
}

}  // namespace

Session::Session(StoredSession stored, v1::SessionConfig config, Limits limits,
                 std::uint64_t checkpoint_every)
    : stored_(std::move(stored)),
      config_(std::move(config)),
      limits_(limits),
      oldex_(DelimiterOptionsOf(config_)),
      checkpoint_every_(checkpoint_every),
      snapshot_(std::make_shared<Snapshot>()) {}

absl::StatusOr<v1::TrainResponse> Session::Train(const v1::TrainRequest& request, Store& store) {
  return std::move(TrainMany({&request}, store).front());
}

std::vector<absl::StatusOr<v1::TrainResponse>> Session::TrainMany(
    const std::vector<const v1::TrainRequest*>& requests, Store& store) {
  Prepared prepared = Prepare(requests);  // outside the lock
  // The backlog bound: sequences waiting for this session's trainer (arrived, not yet trained).
  std::size_t count = 0;
  for (const AppendItem& item : prepared.items) count += item.sequences.size();
  const std::size_t before = backlog_.fetch_add(count);
  if (before > 0 && before + count > limits_.max_session_backlog) {  // alone, any size passes
    backlog_ -= count;
    return {absl::ResourceExhaustedError(
        absl::StrCat("session '", stored_.name, "' has ", before,
                     " sequences waiting to train (at most ", limits_.max_session_backlog,
                     "); nothing of this request was stored: send it again shortly"))};
  }
  struct Release {
    std::atomic<std::size_t>& backlog;
    std::size_t count;
    ~Release() { backlog -= count; }
  } release{backlog_, count};
  std::lock_guard lock(train_mu_);
  OrderIterationEnds(prepared);
  std::vector<absl::StatusOr<v1::TrainResponse>> out;
  if (!prepared.items.empty()) {
    out = StoreAndApply(prepared, requests, store);
    if (!out.back().ok()) return out;  // nothing stored, nothing applied
  }
  if (!prepared.failure.ok()) out.push_back(prepared.failure);
  return out;
}

Session::Prepared Session::Prepare(const std::vector<const v1::TrainRequest*>& requests) const {
  Prepared p;
  for (const v1::TrainRequest* request : requests) {
    if (static_cast<std::size_t>(request->sequences_size()) > limits_.max_sequences_per_request) {
      p.failure = absl::InvalidArgumentError(absl::StrCat(request->sequences_size(),
                                                          " sequences in one request; at most ",
                                                          limits_.max_sequences_per_request));
      return p;
    }
    if (request->end_iteration() < 0) {
      p.failure = absl::InvalidArgumentError("end_iteration is negative");
      return p;
    }
    std::vector<behavior::JointSequence> seqs;
    AppendItem item;
    for (int i = 0; i < request->sequences_size(); ++i) {
      const v1::JointSequence& s = request->sequences(i);
      const std::string where = absl::StrCat("sequences[", i, "]");
      auto seq = ToSequence(s, config_, limits_, where, true);
      if (!seq.ok()) {
        p.failure = seq.status();
        return p;
      }
      if (absl::Status fresh = CheckNewSequence(s, where); !fresh.ok()) {
        p.failure = std::move(fresh);
        return p;
      }
      seqs.push_back(*std::move(seq));
      item.sequences.push_back({s.robot_id(), s.sequence_id(), s.SerializeAsString()});
    }
    item.end_iteration = request->end_iteration();
    p.sequences.push_back(std::move(seqs));
    p.items.push_back(std::move(item));
  }
  return p;
}

void Session::OrderIterationEnds(Prepared& p) const {
  int last = oldex_.iteration();
  for (std::size_t i = 0; i < p.items.size(); ++i) {
    const int end = p.items[i].end_iteration;
    if (end > last + 1) {
      p.failure = absl::FailedPreconditionError(
          absl::StrCat("end_iteration ", end, " skips ahead: iteration ", last,
                       " is the last ended, so the next is ", last + 1));
      p.items.resize(i);
      p.sequences.resize(i);
      return;
    }
    if (end <= last) {
      p.items[i].end_iteration = 0;
    } else {
      last = end;
    }
  }
}

std::vector<absl::StatusOr<v1::TrainResponse>> Session::StoreAndApply(
    Prepared& p, const std::vector<const v1::TrainRequest*>& requests, Store& store) {
  auto appended = store.Append(stored_.id, p.items);
  if (!appended.ok()) return {appended.status()};
  applied_position_ = std::max(applied_position_, appended->last_position);
  std::vector<absl::StatusOr<v1::TrainResponse>> out;
  for (std::size_t i = 0; i < p.items.size(); ++i) {
    for (const SequenceRecord& r : p.items[i].sequences) {
      NoteId(r.robot_id, r.sequence_id);
      log_bytes_since_checkpoint_ += r.payload.size();
    }
    std::vector<behavior::JointSequence> apply;
    for (std::size_t k = 0; k < p.sequences[i].size(); ++k) {
      if (appended->fresh[i][k]) apply.push_back(std::move(p.sequences[i][k]));
    }
    v1::TrainResponse response;
    response.set_request_id(requests[i]->request_id());
    response.set_accepted(static_cast<std::uint32_t>(apply.size()));
    response.set_duplicates(static_cast<std::uint32_t>(p.sequences[i].size() - apply.size()));
    for (const context::ContextEvent& e : Apply(apply, p.items[i].end_iteration)) {
      *response.add_events() = context::ToProto(e);
    }
    response.set_iterations_ended(oldex_.iteration());
    out.push_back(std::move(response));
  }
  Publish();
  CheckpointIfDue(store);
  return out;
}

void Session::CheckpointIfDue(Store& store) {
  if (checkpoint_every_ == 0 || sequences_ - sequences_at_checkpoint_ < checkpoint_every_ ||
      log_bytes_since_checkpoint_ < checkpoint_bytes_) {
    return;
  }
  // The requests are durable and acknowledged whatever happens here: a checkpoint that cannot
  // be stored only means a longer replay at the next start.
  if (auto s = WriteCheckpointLocked(store); !s.ok()) {
    spdlog::warn("session '{}': checkpoint not stored: {}", stored_.name, s.ToString());
  }
}

absl::Status Session::Restore(const Checkpoint& checkpoint) {
  std::lock_guard lock(train_mu_);
  v1::SessionCheckpoint saved;
  if (!saved.ParseFromString(checkpoint.payload)) {
    return absl::InvalidArgumentError("the checkpoint does not parse");
  }
  if (saved.format_version() != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("checkpoint format_version ", saved.format_version(), " is not 1"));
  }
  auto restored = context::RestoreState(DelimiterOptionsOf(config_), saved.oldex());
  if (!restored.ok()) return restored.status();
  oldex_ = *std::move(restored);
  sequences_ = sequences_at_checkpoint_ = saved.sequences();
  applied_position_ = checkpoint_position_ = checkpoint.position;
  checkpoint_bytes_ = checkpoint.payload.size();
  {
    std::lock_guard ids(ids_mu_);
    last_ids_ = {saved.last_sequence_ids().begin(), saved.last_sequence_ids().end()};
  }
  std::lock_guard events(events_mu_);
  events_.clear();
  for (const context::ContextEvent& e : oldex_.events()) {
    *events_.emplace_back().mutable_context() = context::ToProto(e);
  }
  return absl::OkStatus();
}

absl::Status Session::WriteCheckpoint(Store& store) {
  std::lock_guard lock(train_mu_);
  if (applied_position_ == checkpoint_position_) return absl::OkStatus();
  return WriteCheckpointLocked(store);
}

absl::Status Session::WriteCheckpointLocked(Store& store) {
  v1::SessionCheckpoint saved;
  saved.set_format_version(1);
  *saved.mutable_oldex() = context::SaveState(oldex_);
  saved.set_sequences(sequences_);
  {
    std::lock_guard ids(ids_mu_);
    saved.mutable_last_sequence_ids()->insert(last_ids_.begin(), last_ids_.end());
  }
  std::string payload = saved.SerializeAsString();
  const std::size_t bytes = payload.size();
  OLDEX_RETURN_IF_ERROR(store.SaveCheckpoint(stored_.id, {applied_position_, std::move(payload)}));
  checkpoint_bytes_ = bytes;
  log_bytes_since_checkpoint_ = 0;
  checkpoint_position_ = applied_position_;
  sequences_at_checkpoint_ = sequences_;
  spdlog::debug("session '{}': checkpoint of {} bytes at {} sequences, {} iterations", stored_.name,
                bytes, sequences_, oldex_.iteration());
  return absl::OkStatus();
}

absl::Status Session::Replay(const LogRecord& record) {
  std::lock_guard lock(train_mu_);
  applied_position_ = record.position;
  if (record.sequence) {
    v1::JointSequence s;
    if (!s.ParseFromString(record.sequence->payload)) {
      return absl::DataLossError(absl::StrCat("session '", stored_.name, "': a stored sequence of ",
                                              record.sequence->robot_id, " does not parse"));
    }
    auto seq = ToSequence(s, config_, limits_, "stored sequence", true);
    if (!seq.ok()) {
      return absl::DataLossError(
          absl::StrCat("session '", stored_.name, "': ", seq.status().message()));
    }
    NoteId(record.sequence->robot_id, record.sequence->sequence_id);
    log_bytes_since_checkpoint_ += record.sequence->payload.size();
    Apply({*std::move(seq)}, 0);
    return absl::OkStatus();
  }
  if (record.end_iteration != oldex_.iteration() + 1) {
    return absl::DataLossError(absl::StrCat("session '", stored_.name, "': the log ends iteration ",
                                            record.end_iteration, " after iteration ",
                                            oldex_.iteration()));
  }
  Apply({}, record.end_iteration);
  return absl::OkStatus();
}

std::vector<context::ContextEvent> Session::Apply(
    const std::vector<behavior::JointSequence>& sequences, int end_iteration) {
  for (const behavior::JointSequence& s : sequences) {
    // Validated sequences are numeric and labelled, which Observe always accepts.
    (void)oldex_.Observe(context::ToExample(s));
  }
  sequences_ += sequences.size();
  std::vector<context::ContextEvent> events;
  if (end_iteration > 0) events = oldex_.EndIteration();
  if (!events.empty()) {
    std::lock_guard lock(events_mu_);
    for (const context::ContextEvent& e : events)
      *events_.emplace_back().mutable_context() = context::ToProto(e);
    events_cv_.notify_all();
  }
  return events;
}

void Session::Publish() {
  auto next = std::make_shared<Snapshot>();
  next->iterations_ended = oldex_.iteration();
  next->sequences = sequences_;
  next->current_context = oldex_.current_context();
  const std::shared_ptr<const Snapshot> previous = snapshot();
  if (previous->iterations_ended == next->iterations_ended &&
      previous->models->contexts.size() == oldex_.contexts().size()) {
    next->models = previous->models;  // no iteration ended: the models are the same
  } else {
    next->models = BuildModels();
  }
  std::lock_guard lock(snapshot_mu_);
  snapshot_ = std::move(next);
}

std::shared_ptr<const Models> Session::BuildModels() {
  auto models = std::make_shared<Models>();
  // The tree a context serves (its own, or its virtually pruned view: SessionConfig.prune) and
  // its tests, into `m`.
  auto serve = [&](const iti::Tree& t, ContextModel& m) {
    auto tree = std::make_shared<const iti::Tree>(config_.prune() ? iti::VirtuallyPrune(t) : t);
    auto tests = std::make_shared<std::vector<std::string>>(tree->nodes().size());
    for (std::size_t i = 0; i < tree->nodes().size(); ++i) {
      if (!tree->nodes()[i].is_leaf) (*tests)[i] = tree->DescribeTest(tree->nodes()[i].test);
    }
    m.tree = std::move(tree);
    m.tests = std::move(tests);
  };
  for (const context::Context& c : oldex_.contexts()) {
    // Everything but the final tree, which snapshots share by pointer.
    ContextModel m{static_cast<const context::ContextInfo&>(c), nullptr, nullptr};
    if (c.final_tree) {
      auto& [spans, closed] = closed_trees_[c.id];
      if (!closed.tree || spans != c.spans.size()) {
        serve(*c.final_tree, closed);
        spans = c.spans.size();
      }
      m.tree = closed.tree;
      m.tests = closed.tests;
    } else {
      closed_trees_.erase(c.id);
      const iti::Tree& current = oldex_.CurrentTree();
      if (const std::size_t cut_short = current.ImpureLeavesAt(iti::kDefaultMaxDepth);
          cut_short > 0 && at_depth_limit_.insert(c.id).second) {
        spdlog::warn(
            "session '{}': context {}'s tree reached the depth limit ({} levels); leaves there "
            "that hold more than one class, which ITI without the limit may split further: {} "
            "(docs/iti.md, \"Depth limit\")",
            stored_.name, c.id, iti::kDefaultMaxDepth, cut_short);
      }
      serve(current, m);
    }
    models->contexts.push_back(std::move(m));
  }
  models->by_configuration = oldex_.ServingContexts();
  models->frames = oldex_.frames();
  return models;
}

void Session::FinishReplay() {
  std::lock_guard lock(train_mu_);
  Publish();
}

std::shared_ptr<const Snapshot> Session::snapshot() const {
  std::lock_guard lock(snapshot_mu_);
  return snapshot_;
}

absl::StatusOr<v1::ClassifyResponse> Session::Classify(const v1::JointSequence& sequence,
                                                       std::optional<int> context,
                                                       v1::ContextChoice choice) const {
  if (!v1::ContextChoice_IsValid(choice)) {
    return absl::InvalidArgumentError(absl::StrCat("choice ", choice, " is not a ContextChoice"));
  }
  if (context && choice != v1::CONTEXT_CHOICE_UNSPECIFIED) {
    return absl::InvalidArgumentError(absl::StrCat("context (", *context, ") and choice (",
                                                   v1::ContextChoice_Name(choice),
                                                   ") are exclusive: give one"));
  }
  auto seq = ToSequence(sequence, config_, limits_, "sequence", false);
  if (!seq.ok()) return seq.status();
  OLDEX_RETURN_IF_ERROR(CheckNewSequence(sequence, "sequence"));
  const std::shared_ptr<const Snapshot> snap = snapshot();
  if (snap->models->contexts.empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("session '", stored_.name, "' has no model yet: no iteration has ended"));
  }
  // Compensated and configured as training does it (OLDEX's rules, along its frames).
  context::Example example = context::ToExample(*seq);
  context::Compensate(example, snap->models->frames);
  const context::Configuration configuration = context::ConfigurationOf({&example, 1});
  int chosen;
  v1::ClassifyResponse r;
  if (context) {
    if (*context < 0 || static_cast<std::size_t>(*context) >= snap->models->contexts.size()) {
      return absl::NotFoundError(absl::StrCat("session '", stored_.name, "' has no context ",
                                              *context, " (it has ", snap->models->contexts.size(),
                                              ")"));
    }
    chosen = *context;
  } else {
    auto it = snap->models->by_configuration.find(configuration);
    if (it == snap->models->by_configuration.end()) {
      std::vector<std::string> known;
      for (const auto& [c, id] : snap->models->by_configuration) known.push_back(Describe(c));
      return absl::FailedPreconditionError(absl::StrCat(
          "no context of session '", stored_.name, "' has the sequence's configuration ",
          Describe(configuration), "; stored configurations: ", absl::StrJoin(known, ", ")));
    }
    chosen = it->second;
    if (choice == v1::CONTEXT_CHOICE_BEST) chosen = ChooseBest(*snap->models, example, chosen, r);
  }
  const ContextModel& model = snap->models->contexts[static_cast<std::size_t>(chosen)];
  const iti::Tree& tree = *model.tree;
  const context::ContextPrediction predicted = context::Predict(tree, chosen, example);
  const iti::Prediction& p = predicted.prediction;
  r.set_label(predicted.label);
  r.set_context(chosen);
  for (std::size_t c = 0; c < tree.schema().classes().size(); ++c) {
    v1::ClassScore* s = r.add_scores();
    s->set_label(tree.schema().classes()[c]);
    s->set_count(c < p.class_counts.size() ? p.class_counts[c] : 0);
    s->set_probability(c < p.probabilities.size() ? p.probabilities[c] : 0);
  }
  for (const iti::PathStep& step : p.path) {
    v1::PathStep* s = r.add_path();
    s->set_test((*model.tests)[static_cast<std::size_t>(step.node)]);
    s->set_passed(step.went_left);
  }
  return r;
}

int Session::ChooseBest(const Models& models, const context::Example& example, int serving,
                        v1::ClassifyResponse& r) {
  const context::Configuration& configuration =
      models.contexts[static_cast<std::size_t>(serving)].info.configuration;
  std::vector<v1::ContextScore> scores;
  for (const ContextModel& m : models.contexts) {
    if (m.info.configuration != configuration) continue;
    const context::ContextPrediction p = context::Predict(*m.tree, m.info.id, example);
    v1::ContextScore& s = scores.emplace_back();
    s.set_context(m.info.id);
    s.set_label(p.label);
    s.set_confidence(p.confidence);
    s.set_leaf_instances(p.leaf_instances);
  }
  // Best first; ties to the serving context, then the lower id.
  std::stable_sort(scores.begin(), scores.end(),
                   [serving](const v1::ContextScore& a, const v1::ContextScore& b) {
                     if (a.confidence() != b.confidence()) return a.confidence() > b.confidence();
                     return a.context() == serving && b.context() != serving;
                   });
  const v1::ContextScore& best = scores.front();
  const auto serving_score = std::find_if(
      scores.begin(), scores.end(), [serving](const auto& s) { return s.context() == serving; });
  const std::string serving_says =
      serving_score == scores.end()
          ? ""
          : absl::StrFormat("; the serving context %d says '%s' at %.3f", serving,
                            serving_score->label(), serving_score->confidence());
  r.set_reason(absl::StrFormat(
      "context %d of %d with configuration %s is the most confident: '%s' at %.3f (a leaf of "
      "%u instances)%s",
      best.context(), scores.size(), Describe(configuration), best.label(), best.confidence(),
      best.leaf_instances(),
      best.context() == serving ? "; it is the configuration's serving context" : serving_says));
  for (v1::ContextScore& s : scores) *r.add_candidates() = std::move(s);
  return r.candidates(0).context();
}

std::vector<v1::SessionEvent> Session::EventsFrom(std::size_t from,
                                                  std::chrono::milliseconds wait) const {
  std::unique_lock lock(events_mu_);
  events_cv_.wait_for(lock, wait, [&] { return closed_ || events_.size() > from; });
  if (from >= events_.size()) return {};
  return {events_.begin() + static_cast<std::ptrdiff_t>(from), events_.end()};
}

std::size_t Session::event_count() const {
  std::lock_guard lock(events_mu_);
  return events_.size();
}

void Session::PublishChain(const v1::Chain& chain) {
  std::lock_guard lock(events_mu_);
  *events_.emplace_back().mutable_chain() = chain;
  events_cv_.notify_all();
}

std::uint64_t Session::LastSequenceId(const std::string& robot_id) const {
  std::lock_guard lock(ids_mu_);
  auto it = last_ids_.find(robot_id);
  return it == last_ids_.end() ? 0 : it->second;
}

void Session::NoteId(const std::string& robot_id, std::uint64_t sequence_id) {
  std::lock_guard lock(ids_mu_);
  std::uint64_t& last = last_ids_[robot_id];
  last = std::max(last, sequence_id);
}

void Session::Close() {
  std::lock_guard lock(events_mu_);
  closed_ = true;
  events_cv_.notify_all();
}

bool Session::closed() const {
  std::lock_guard lock(events_mu_);
  return closed_;
}

}  // namespace oldex::server
