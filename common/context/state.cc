#include "common/context/state.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "common/iti/tree_proto.h"
#include "common/util/status_macros.h"

namespace oldex::context {
namespace {

template <typename Strings>
std::vector<std::string> ToStrings(const Strings& in) {
  return {in.begin(), in.end()};
}

template <typename Field>
void AddAll(const std::vector<std::string>& from, Field* to) {
  for (const std::string& s : from) to->Add(std::string(s));
}

absl::Status Corrupt(const std::string& where, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("OLDEX state: ", where, ": ", what));
}

v1::Example ToProto(const Example& e) {
  v1::Example m;
  m.set_label(e.label);
  for (const auto& [name, value] : e.values) {
    v1::ExampleValue* v = m.add_values();
    v->set_name(name);
    if (const double* d = std::get_if<double>(&value)) {
      v->set_number(*d);
    } else {
      v->set_symbol(std::get<std::string>(value));
    }
  }
  return m;
}

absl::StatusOr<Example> FromProto(const v1::Example& m, const std::string& where) {
  Example e{m.label(), {}};
  for (const v1::ExampleValue& v : m.values()) {
    Value value;
    switch (v.value_case()) {
      case v1::ExampleValue::kNumber:
        value = v.number();
        break;
      case v1::ExampleValue::kSymbol:
        value = v.symbol();
        break;
      default:
        return Corrupt(where, absl::StrCat("value '", v.name(), "' is neither number nor symbol"));
    }
    if (!e.values.emplace(v.name(), std::move(value)).second) {
      return Corrupt(where, absl::StrCat("value '", v.name(), "' twice"));
    }
  }
  return e;
}

IterationErrors FromProto(const v1::ErrorCount& m) { return {m.errors(), m.examples()}; }

v1::ContextRecord ToProto(const Context& c) {
  v1::ContextRecord m;
  m.set_id(c.id);
  AddAll(c.configuration, m.mutable_configuration());
  for (const Span& s : c.spans) {
    v1::Span* p = m.add_spans();
    p->set_first_iteration(s.first);
    p->set_last_iteration(s.last);
  }
  m.set_reason(ToProto(c.reason));
  m.set_derived_from(c.derived_from);
  m.set_instances(c.instances);
  if (c.final_tree) *m.mutable_final_tree() = iti::ToProto(*c.final_tree);
  for (const IterationErrors& e : c.errors.iterations()) *m.add_errors() = ToProto(e);
  m.set_tolerance(c.tolerance);
  return m;
}

absl::StatusOr<Context> FromProto(const v1::ContextRecord& m, int index) {
  const std::string where = absl::StrCat("contexts[", index, "]");
  if (m.id() != index) return Corrupt(where, absl::StrCat("has id ", m.id()));
  if (m.derived_from() < -1 || m.derived_from() >= index) {
    return Corrupt(where, absl::StrCat("is derived from ", m.derived_from()));
  }
  if (m.spans().empty()) return Corrupt(where, "has no span");
  Context c;
  c.id = m.id();
  c.configuration = ToStrings(m.configuration());
  if (!std::is_sorted(c.configuration.begin(), c.configuration.end())) {
    return Corrupt(where, "configuration is not sorted");
  }
  for (const v1::Span& s : m.spans()) c.spans.push_back({s.first_iteration(), s.last_iteration()});
  OLDEX_ASSIGN_OR_RETURN(c.reason, context::FromProto(m.reason()));
  c.derived_from = m.derived_from();
  c.instances = m.instances();
  if (m.has_final_tree()) {
    auto tree = iti::FromProto(m.final_tree());
    if (!tree.ok()) return Corrupt(where, tree.status().message());
    c.final_tree = *std::move(tree);
  }
  if (static_cast<std::size_t>(m.errors_size()) > ErrorWindow::kMaxIterations) {
    return Corrupt(where, absl::StrCat("has ", m.errors_size(), " iterations of errors"));
  }
  for (const v1::ErrorCount& e : m.errors()) {
    if (e.errors() > e.examples()) {
      return Corrupt(where, absl::StrCat(e.errors(), " errors in ", e.examples(), " examples"));
    }
    c.errors.Append(FromProto(e));
  }
  if (!(m.tolerance() >= 0 && m.tolerance() <= 1)) {
    return Corrupt(where, absl::StrCat("tolerance ", m.tolerance()));
  }
  c.tolerance = m.tolerance();
  return c;
}

v1::ModelRecord ToProto(const Configuration& configuration, int context,
                        const iti::Inducer& model) {
  v1::ModelRecord m;
  AddAll(configuration, m.mutable_configuration());
  m.set_context(context);
  for (const iti::Attribute& a : model.schema().attributes()) *m.add_attributes() = iti::ToProto(a);
  AddAll(model.schema().classes(), m.mutable_classes());
  const std::vector<iti::InstanceId> ids = model.StoredIds();
  m.mutable_values()->Reserve(static_cast<int>(ids.size() * model.schema().num_attributes()));
  for (iti::InstanceId id : ids) {
    const iti::Instance x = *model.Stored(id);  // listed by StoredIds, so stored
    for (double v : x.values) m.add_values(v);
    m.add_labels(x.label);
  }
  return m;
}

absl::StatusOr<iti::Inducer> FromProto(const v1::ModelRecord& m, const DelimiterOptions& options,
                                       const std::string& where) {
  std::vector<iti::Attribute> attributes;
  for (const v1::Attribute& a : m.attributes()) {
    auto attribute = iti::FromProto(a);
    if (!attribute.ok()) return Corrupt(where, attribute.status().message());
    attributes.push_back(*std::move(attribute));
  }
  const std::size_t width = attributes.size();
  iti::Schema schema(std::move(attributes), ToStrings(m.classes()));
  if (auto s = schema.Validate(); !s.ok()) return Corrupt(where, s.message());
  if (static_cast<std::size_t>(m.values_size()) != width * m.labels_size()) {
    return Corrupt(where, absl::StrCat(m.values_size(), " values for ", m.labels_size(),
                                       " instances of ", width, " attributes"));
  }
  std::vector<iti::Instance> instances(static_cast<std::size_t>(m.labels_size()));
  for (std::size_t i = 0; i < instances.size(); ++i) {
    instances[i].values.assign(m.values().begin() + static_cast<int>(i * width),
                               m.values().begin() + static_cast<int>((i + 1) * width));
    instances[i].label = m.labels(static_cast<int>(i));
  }
  auto model = iti::Inducer::BuildBatch(std::move(schema), instances, {.metric = options.metric});
  if (!model.ok()) return Corrupt(where, model.status().message());
  return model;
}

}  // namespace

v1::ErrorCount ToProto(const IterationErrors& e) {
  v1::ErrorCount m;
  m.set_errors(e.errors);
  m.set_examples(e.examples);
  return m;
}

v1::EventKind ToProto(EventKind kind) {
  switch (kind) {
    case EventKind::kStart:
      return v1::EVENT_KIND_START;
    case EventKind::kDrift:
      return v1::EVENT_KIND_DRIFT;
    case EventKind::kConfiguration:
      return v1::EVENT_KIND_CONFIGURATION;
    case EventKind::kRecurrence:
      return v1::EVENT_KIND_RECURRENCE;
  }
  return v1::EVENT_KIND_UNSPECIFIED;
}

absl::StatusOr<EventKind> FromProto(v1::EventKind kind) {
  switch (kind) {
    case v1::EVENT_KIND_START:
      return EventKind::kStart;
    case v1::EVENT_KIND_DRIFT:
      return EventKind::kDrift;
    case v1::EVENT_KIND_CONFIGURATION:
      return EventKind::kConfiguration;
    case v1::EVENT_KIND_RECURRENCE:
      return EventKind::kRecurrence;
    default:
      return absl::InvalidArgumentError(absl::StrCat("unknown event kind ", kind));
  }
}

v1::ContextEvent ToProto(const ContextEvent& e) {
  v1::ContextEvent m;
  m.set_iteration(e.iteration);
  m.set_kind(ToProto(e.kind));
  m.set_from_context(e.from_context);
  m.set_to_context(e.to_context);
  AddAll(e.removed, m.mutable_removed_attributes());
  AddAll(e.added, m.mutable_added_attributes());
  AddAll(e.old_tests, m.mutable_old_tests());
  AddAll(e.new_tests, m.mutable_new_tests());
  if (e.evidence) {
    const Evidence& x = *e.evidence;
    v1::DriftEvidence* v = m.mutable_evidence();
    *v->mutable_before() = ToProto(x.before);
    *v->mutable_after() = ToProto(x.after);
    v->set_iterations_after(x.iterations_after);
    v->set_p_value(x.p_value);
    v->set_threshold(x.threshold);
    if (e.kind == EventKind::kRecurrence) {
      *v->mutable_reused_now() = ToProto(x.reused_now);
      *v->mutable_reused_settled() = ToProto(x.reused_settled);
    }
  }
  return m;
}

absl::StatusOr<ContextEvent> FromProto(const v1::ContextEvent& m) {
  ContextEvent e;
  e.iteration = m.iteration();
  OLDEX_ASSIGN_OR_RETURN(e.kind, FromProto(m.kind()));
  e.from_context = m.from_context();
  e.to_context = m.to_context();
  e.removed = ToStrings(m.removed_attributes());
  e.added = ToStrings(m.added_attributes());
  e.old_tests = ToStrings(m.old_tests());
  e.new_tests = ToStrings(m.new_tests());
  if (m.has_evidence()) {
    const v1::DriftEvidence& v = m.evidence();
    e.evidence = Evidence{.before = FromProto(v.before()),
                          .after = FromProto(v.after()),
                          .iterations_after = v.iterations_after(),
                          .p_value = v.p_value(),
                          .threshold = v.threshold(),
                          .reused_now = FromProto(v.reused_now()),
                          .reused_settled = FromProto(v.reused_settled())};
  }
  return e;
}

v1::OldexState SaveState(const Delimiter& d) {
  v1::OldexState m;
  m.set_iteration(d.iteration_);
  for (const Example& e : d.pending_) *m.add_pending() = ToProto(e);
  for (const auto& [name, symbolic] : d.symbolic_) {
    v1::AttributeType* t = m.add_attribute_types();
    t->set_name(name);
    t->set_symbolic(symbolic);
  }
  for (const auto& [source, names] : d.frames_) {
    v1::SourceFrames* f = m.add_frames();
    f->set_source(source);
    AddAll(names, f->mutable_attributes());
  }
  for (const Context& c : d.contexts_) *m.add_contexts() = ToProto(c);
  for (const ContextEvent& e : d.events_) *m.add_events() = ToProto(e);
  for (const auto& [configuration, contexts] : d.library_.entries()) {
    for (int context : contexts) {
      *m.add_models() = ToProto(configuration, context, d.library_.Model(context));
    }
  }
  m.set_current_context(d.current_);
  AddAll(d.configuration_, m.mutable_configuration());
  for (const auto& [source, iterations] : d.absent_for_) {
    v1::SourceAbsence* a = m.add_absent_for();
    a->set_source(source);
    a->set_iterations(iterations);
  }
  m.set_iterations_in_context(d.iterations_in_context_);
  return m;
}

absl::StatusOr<Delimiter> RestoreState(const DelimiterOptions& options, const v1::OldexState& m) {
  Delimiter d(options);
  if (m.iteration() < 0 || m.iterations_in_context() < 0) {
    return Corrupt("iteration", "is negative");
  }
  d.iteration_ = m.iteration();
  for (int i = 0; i < m.pending_size(); ++i) {
    OLDEX_ASSIGN_OR_RETURN(Example e, FromProto(m.pending(i), absl::StrCat("pending[", i, "]")));
    d.pending_.push_back(std::move(e));
  }
  for (const v1::AttributeType& t : m.attribute_types()) d.symbolic_[t.name()] = t.symbolic();
  for (const v1::SourceFrames& f : m.frames()) {
    for (const std::string& name : f.attributes()) {
      if (!d.symbolic_.count(name)) {
        return Corrupt("frames", absl::StrCat("attribute '", name, "' has no type"));
      }
    }
    d.frames_[f.source()] = ToStrings(f.attributes());
  }
  for (int i = 0; i < m.contexts_size(); ++i) {
    OLDEX_ASSIGN_OR_RETURN(Context c, FromProto(m.contexts(i), i));
    d.contexts_.push_back(std::move(c));
  }
  const int contexts = m.contexts_size();
  for (int i = 0; i < m.events_size(); ++i) {
    auto e = FromProto(m.events(i));
    if (!e.ok()) return Corrupt(absl::StrCat("events[", i, "]"), e.status().message());
    if (e->to_context < 0 || e->to_context >= contexts || e->from_context < -1 ||
        e->from_context >= contexts) {
      return Corrupt(absl::StrCat("events[", i, "]"), "names a context that does not exist");
    }
    d.events_.push_back(*std::move(e));
  }
  for (int i = 0; i < m.models_size(); ++i) {
    const v1::ModelRecord& r = m.models(i);
    const std::string where = absl::StrCat("models[", i, "]");
    if (r.context() < 0 || r.context() >= contexts) {
      return Corrupt(where, absl::StrCat("names context ", r.context()));
    }
    const Configuration configuration = ToStrings(r.configuration());
    const std::vector<int>& stored = d.library_.Contexts(configuration);
    if (std::find(stored.begin(), stored.end(), r.context()) != stored.end()) {
      return Corrupt(where, absl::StrCat("context ", r.context(), " stored twice"));
    }
    if (stored.size() >= d.library_.per_configuration()) {
      return Corrupt(where, absl::StrCat("more than ", d.library_.per_configuration(),
                                         " models of one configuration"));
    }
    OLDEX_ASSIGN_OR_RETURN(iti::Inducer model, FromProto(r, options, where));
    d.library_.Store(configuration, r.context(), std::move(model));
  }
  d.current_ = m.current_context();
  if (d.current_ < -1 || d.current_ >= contexts) {
    return Corrupt("current_context", absl::StrCat(d.current_, " does not exist"));
  }
  d.configuration_ = ToStrings(m.configuration());
  if (d.current_ >= 0) {
    if (d.library_.Find(d.configuration_) != d.current_) {
      return Corrupt("current_context", "has no model for the current configuration");
    }
    if (d.contexts_[static_cast<std::size_t>(d.current_)].final_tree) {
      return Corrupt("current_context", "is closed");
    }
    // Between iterations the delimiter's "tree after the last iteration" is its current
    // model's tree (every path of EndIteration leaves them equal).
    d.old_tree_ = d.library_.Model(d.current_).Snapshot();
  }
  for (const v1::SourceAbsence& a : m.absent_for()) d.absent_for_[a.source()] = a.iterations();
  d.iterations_in_context_ = m.iterations_in_context();
  return d;
}

}  // namespace oldex::context
