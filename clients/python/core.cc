// core.cc — oldex._core: the C++ ITI inducer and OLDEX delimiter for the Python package
// (clients/python/oldex).  The Python layer encodes data (names, symbols, classes, missing
// values); this layer only moves arrays in and out, releases the GIL while C++ works and turns
// a Status into a Python exception (ValueError for bad input, RuntimeError otherwise).
//
// Values cross as float64: a numeric value as itself, a symbolic one as its symbol's index, a
// missing one as NaN.  Labels cross as class indices (uint32).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "common/context/delimiter.h"
#include "common/context/state.h"
#include "common/iti/inducer.h"
#include "common/iti/prune.h"
#include "common/iti/render.h"
#include "google/protobuf/util/json_util.h"

namespace py = pybind11;

namespace oldex::python {
namespace {

using Matrix = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Labels = py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast>;

void Check(const absl::Status& s) {
  if (s.ok()) return;
  const std::string message(s.message());
  if (s.code() == absl::StatusCode::kInvalidArgument || s.code() == absl::StatusCode::kOutOfRange ||
      s.code() == absl::StatusCode::kNotFound) {
    throw py::value_error(message);
  }
  throw std::runtime_error(message);
}

template <typename T>
T Value(absl::StatusOr<T> v) {
  Check(v.status());
  return *std::move(v);
}

iti::Metric MetricOf(const std::string& name) {
  const auto m = iti::ParseMetric(name);
  if (!m) throw py::value_error("metric '" + name + "': use 'ks', 'gain' or 'gain-ratio'");
  return *m;
}

// Rows copies a (n, attributes) matrix into instances (labels 0), checking its width.
std::vector<iti::Instance> Rows(const Matrix& x, std::size_t attributes) {
  if (x.ndim() != 2) throw py::value_error("X must be two-dimensional");
  if (static_cast<std::size_t>(x.shape(1)) != attributes) {
    throw py::value_error("X has " + std::to_string(x.shape(1)) + " columns; the model has " +
                          std::to_string(attributes) + " attributes");
  }
  const auto v = x.unchecked<2>();
  std::vector<iti::Instance> out(static_cast<std::size_t>(x.shape(0)));
  for (py::ssize_t i = 0; i < x.shape(0); ++i) {
    out[static_cast<std::size_t>(i)].values.assign(v.data(i, 0), v.data(i, 0) + x.shape(1));
  }
  return out;
}

// Tree: a snapshot of a tree (immutable).
class Tree {
 public:
  explicit Tree(iti::Tree tree) : tree_(std::move(tree)) {}

  py::array_t<std::uint32_t> Predict(const Matrix& x) const {
    const std::vector<iti::Instance> rows = Rows(x, tree_.schema().num_attributes());
    py::array_t<std::uint32_t> out(static_cast<py::ssize_t>(rows.size()));
    auto o = out.mutable_unchecked<1>();
    {
      py::gil_scoped_release release;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        o(static_cast<py::ssize_t>(i)) = tree_.Classify(rows[i]).label;
      }
    }
    return out;
  }

  py::array_t<double> PredictProba(const Matrix& x) const {
    const std::vector<iti::Instance> rows = Rows(x, tree_.schema().num_attributes());
    const std::size_t k = tree_.schema().num_classes();
    py::array_t<double> out({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(k)});
    auto o = out.mutable_unchecked<2>();
    {
      py::gil_scoped_release release;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const iti::Prediction p = tree_.Classify(rows[i]);
        for (std::size_t c = 0; c < k; ++c) {
          o(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(c)) = p.probabilities[c];
        }
      }
    }
    return out;
  }

  // Nodes: one dict per node, in the tree's own order (node 0 is the root).
  py::list Nodes() const {
    py::list out;
    const iti::Schema& schema = tree_.schema();
    for (std::size_t i = 0; i < tree_.nodes().size(); ++i) {
      const iti::TreeNode& n = tree_.nodes()[i];
      py::dict d;
      d["index"] = i;
      d["leaf"] = n.is_leaf;
      d["label"] = schema.classes()[n.label];
      d["counts"] = n.class_counts;
      if (!n.is_leaf) {
        const iti::Attribute& a = schema.attributes()[n.test.attribute];
        d["attribute"] = a.name;
        if (n.test.kind == iti::AttributeKind::kNumeric) {
          d["cut"] = n.test.cut;
        } else {
          d["symbol"] = a.symbols[n.test.symbol];
        }
        d["test"] = tree_.DescribeTest(n.test);
        d["merit"] = n.test.merit;
        d["left"] = n.left;
        d["right"] = n.right;
        d["pruned"] = n.pruned;
      }
      out.append(std::move(d));
    }
    return out;
  }

  Tree Pruned() const { return Tree(iti::VirtuallyPrune(tree_)); }
  std::string Text() const { return iti::TextLegend(tree_) + iti::ToText(tree_); }
  std::string Json(int indent) const { return iti::ToJson(tree_, indent); }
  std::string Dot(const std::string& title) const { return iti::ToDot(tree_, {.title = title}); }
  const iti::Tree& tree() const { return tree_; }

 private:
  iti::Tree tree_;
};

// Inducer: the incremental tree over a schema the Python layer grows.
class Inducer {
 public:
  // `attributes`: (name, symbols) pairs; symbols None for a numeric attribute.
  Inducer(const std::vector<std::pair<std::string, std::optional<std::vector<std::string>>>>&
              attributes,
          std::vector<std::string> classes, const std::string& metric, bool lazy,
          const std::string& restructure, std::int64_t max_depth)
      : inducer_(MakeSchema(attributes, std::move(classes)),
                 MakeOptions(metric, lazy, restructure, max_depth)) {}

  void AddBatch(const Matrix& x, const Labels& y) {
    std::size_t width = 0;
    {
      std::lock_guard lock(mu_);
      width = inducer_.schema().num_attributes();
    }
    std::vector<iti::Instance> rows = Rows(x, width);
    if (y.ndim() != 1 || static_cast<std::size_t>(y.shape(0)) != rows.size()) {
      throw py::value_error("y must have one label per row of X");
    }
    const auto labels = y.unchecked<1>();
    for (std::size_t i = 0; i < rows.size(); ++i)
      rows[i].label = labels(static_cast<py::ssize_t>(i));
    absl::Status s;
    {
      py::gil_scoped_release release;
      std::lock_guard lock(mu_);
      s = inducer_.AddBatch(rows).status();
    }
    Check(s);
  }

  void AddAttribute(const std::string& name,
                    const std::optional<std::vector<std::string>>& symbols) {
    std::lock_guard lock(mu_);
    Check(inducer_.AddAttribute(symbols ? iti::Attribute::Symbolic(name, *symbols)
                                        : iti::Attribute::Numeric(name)));
  }
  void AddClass(const std::string& name) {
    std::lock_guard lock(mu_);
    (void)Value(inducer_.AddClass(name));
  }
  void AddSymbol(const std::string& attribute, const std::string& symbol) {
    std::lock_guard lock(mu_);
    (void)Value(inducer_.AddSymbol(attribute, symbol));
  }

  // Reorder rebuilds the model under new orders of its classes and symbols (each a permutation
  // of a superset of the old one: new names may join anywhere).  Rebuilding is exact: the tree
  // is the one a batch build on the remapped instances gives.
  void Reorder(const std::vector<std::string>& classes,
               const std::map<std::string, std::vector<std::string>>& symbols) {
    // Pure C++ from here (the arguments are converted): the GIL goes first, then the lock.
    py::gil_scoped_release release;
    std::lock_guard lock(mu_);
    const iti::Schema& old = inducer_.schema();
    std::vector<iti::Attribute> attributes = old.attributes();
    std::vector<std::vector<double>> symbol_map(attributes.size());
    for (std::size_t a = 0; a < attributes.size(); ++a) {
      auto it = symbols.find(attributes[a].name);
      if (attributes[a].kind != iti::AttributeKind::kSymbolic || it == symbols.end()) continue;
      iti::Attribute next = iti::Attribute::Symbolic(attributes[a].name, it->second);
      for (const std::string& s : attributes[a].symbols) {
        const auto at = next.SymbolIndex(s);
        if (!at)
          throw py::value_error("symbol '" + s + "' of " + attributes[a].name + " is dropped");
        symbol_map[a].push_back(*at);
      }
      attributes[a] = std::move(next);
    }
    iti::Schema schema(std::move(attributes), classes);
    std::vector<iti::ClassId> class_map;
    for (const std::string& c : old.classes()) {
      const auto at = schema.ClassIndex(c);
      if (!at) throw py::value_error("class '" + c + "' is dropped");
      class_map.push_back(*at);
    }
    std::vector<iti::Instance> instances;
    for (iti::InstanceId id : inducer_.StoredIds()) {
      iti::Instance x = Value(inducer_.Stored(id));
      x.label = class_map[x.label];
      for (std::size_t a = 0; a < x.values.size(); ++a) {
        if (!symbol_map[a].empty() && !iti::IsMissing(x.values[a])) {
          x.values[a] = symbol_map[a][static_cast<std::size_t>(x.values[a])];
        }
      }
      instances.push_back(std::move(x));
    }
    const iti::InducerOptions options = inducer_.options();
    inducer_ = Value(iti::Inducer::BuildBatch(std::move(schema), instances, options));
  }

  // Instances: every stored instance, as (X, y), in the inducer's order (the tree does not
  // depend on it).
  py::tuple Instances() const {
    std::lock_guard lock(mu_);
    std::vector<iti::Instance> xs;
    for (iti::InstanceId id : inducer_.StoredIds()) xs.push_back(Value(inducer_.Stored(id)));
    const std::size_t width = inducer_.schema().num_attributes();
    py::array_t<double> x({static_cast<py::ssize_t>(xs.size()), static_cast<py::ssize_t>(width)});
    py::array_t<std::uint32_t> y(static_cast<py::ssize_t>(xs.size()));
    auto xv = x.mutable_unchecked<2>();
    auto yv = y.mutable_unchecked<1>();
    for (std::size_t i = 0; i < xs.size(); ++i) {
      for (std::size_t a = 0; a < width; ++a) {
        xv(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(a)) = xs[i].values[a];
      }
      yv(static_cast<py::ssize_t>(i)) = xs[i].label;
    }
    return py::make_tuple(x, y);
  }

  // Encode lays one row given as a dict (name -> value) out along the schema: a name the
  // schema lacks is ignored; None, NaN and a symbol it lacks are missing.  A symbolic
  // attribute's value is str(value).  ValueError for a string given to a numeric attribute, a
  // bool, or infinity.  `complete` is set false when the row brings a name or a symbol the
  // schema lacks.
  // REQUIRES: mu_ held.
  std::vector<double> Encode(const py::dict& values, bool* complete) const {
    const iti::Schema& schema = inducer_.schema();
    if (py::len(by_name_) != schema.num_attributes()) {  // attributes only join, at the end
      by_name_ = py::dict();
      for (std::size_t a = 0; a < schema.num_attributes(); ++a) {
        by_name_[py::str(schema.attributes()[a].name)] = a;
      }
    }
    std::vector<double> row(schema.num_attributes(), iti::kMissing);
    for (const auto& [k, v] : values) {
      // The key's own str object when it is one: a dict lookup on its cached hash.
      const py::object key =
          PyUnicode_Check(k.ptr()) ? py::reinterpret_borrow<py::object>(k) : py::object(py::str(k));
      PyObject* found = PyDict_GetItemWithError(by_name_.ptr(), key.ptr());
      if (!found && PyErr_Occurred()) throw py::error_already_set();
      const std::size_t a = found ? PyLong_AsSize_t(found) : 0;
      const iti::Attribute* attribute = found ? &schema.attributes()[a] : nullptr;
      auto name = [&] { return attribute ? attribute->name : std::string(py::str(k)); };
      if (v.is_none()) continue;
      // Missing as is_missing() reads it in Python: None, or a value unequal to itself (NaN of
      // any type, pandas.NA, NaT).
      PyObject* o = v.ptr();
      const bool boolean =
          PyBool_Check(o) || std::string_view(Py_TYPE(o)->tp_name) == "numpy.bool_";
      double number = iti::kMissing;
      bool have_number = false;
      if (!boolean && (PyFloat_Check(o) || PyLong_Check(o))) {  // the common case, fast
        number = PyFloat_Check(o) ? PyFloat_AS_DOUBLE(o) : v.cast<double>();
        if (std::isnan(number)) continue;
        have_number = true;
      } else if (!boolean && !PyUnicode_Check(o)) {
        // Not PyObject_RichCompareBool: it takes an object as equal to itself, NaN too.
        PyObject* ne = PyObject_RichCompare(o, o, Py_NE);
        const int unequal = ne ? PyObject_IsTrue(ne) : -1;
        Py_XDECREF(ne);
        if (unequal != 0) {
          if (unequal < 0) PyErr_Clear();  // pandas.NA: its comparison is NA, not a bool
          continue;
        }
      }
      if (!attribute) {
        *complete = false;
        continue;
      }
      if (attribute->kind == iti::AttributeKind::kSymbolic) {  // str(value), as in a DataFrame
        const auto symbol = attribute->SymbolIndex(std::string(py::str(v)));
        if (symbol) {
          row[a] = *symbol;
        } else {
          *complete = false;
        }
        continue;
      }
      if (boolean) {
        throw py::value_error("attribute '" + name() + "' is numeric; got a bool");
      }
      if (PyUnicode_Check(o)) {
        throw py::value_error("attribute '" + name() + "' is numeric; got '" +
                              v.cast<std::string>() + "'");
      }
      if (!have_number) {
        try {
          number = v.cast<double>();
        } catch (const py::cast_error&) {
          throw py::value_error("attribute '" + name() + "': " + std::string(py::str(py::repr(v))) +
                                " is not a number");
        }
      }
      if (std::isinf(number)) throw py::value_error("attribute '" + name() + "' is infinite");
      row[a] = number;  // NaN stays missing
    }
    return row;
  }

  py::array_t<double> EncodeRow(const py::dict& values) const {
    std::lock_guard lock(mu_);
    bool complete = true;
    const std::vector<double> row = Encode(values, &complete);
    py::array_t<double> out({py::ssize_t{1}, static_cast<py::ssize_t>(row.size())});
    std::copy(row.begin(), row.end(), out.mutable_data());
    return out;
  }

  // LearnDict adds one row given as a dict with class index `label`, unless it brings a name
  // or symbol the schema lacks: then it adds nothing and returns false (the caller grows the
  // schema and calls again).
  bool LearnDict(const py::dict& values, std::uint32_t label) {
    std::lock_guard lock(mu_);
    bool complete = true;
    iti::Instance x{Encode(values, &complete), label};
    if (!complete) return false;
    Check(inducer_.AddBatch(std::span<const iti::Instance>(&x, 1)).status());  // as add_batch
    return true;
  }

  Tree Snapshot() {
    py::gil_scoped_release release;
    std::lock_guard lock(mu_);
    return Tree(inducer_.Snapshot());
  }
  std::size_t NumInstances() const {
    std::lock_guard lock(mu_);
    return inducer_.num_instances();
  }
  std::vector<std::string> Classes() const {
    std::lock_guard lock(mu_);
    return inducer_.schema().classes();
  }

 private:
  static iti::Schema MakeSchema(
      const std::vector<std::pair<std::string, std::optional<std::vector<std::string>>>>&
          attributes,
      std::vector<std::string> classes) {
    std::vector<iti::Attribute> out;
    for (const auto& [name, symbols] : attributes) {
      out.push_back(symbols ? iti::Attribute::Symbolic(name, *symbols)
                            : iti::Attribute::Numeric(name));
    }
    iti::Schema schema(std::move(out), std::move(classes));
    Check(schema.Validate());  // names non-empty and unique, at least one class
    return schema;
  }
  static iti::InducerOptions MakeOptions(const std::string& metric, bool lazy,
                                         const std::string& restructure, std::int64_t max_depth) {
    const auto r = iti::ParseRestructure(restructure);
    if (!r) {
      throw py::value_error("restructure '" + restructure +
                            "': use 'rebuild', 'adaptive' or 'transpose'");
    }
    if (max_depth < 1 || max_depth > static_cast<std::int64_t>(iti::kMaxTreeDepth)) {
      throw py::value_error(
          absl::StrCat("max_depth ", max_depth, ": use 1 to ", iti::kMaxTreeDepth));
    }
    return {.metric = MetricOf(metric),
            .restructure = *r,
            .lazy = lazy,
            .max_depth = static_cast<std::uint32_t>(max_depth)};
  }

  // Thread safety: one lock over the inducer.  A method that releases the GIL releases it
  // before taking the lock and retakes it after dropping the lock, so a thread never waits
  // for the GIL while holding the lock (no deadlock with a thread that holds the GIL and
  // waits for the lock).
  mutable std::mutex mu_;
  iti::Inducer inducer_;
  mutable py::dict by_name_;  // attribute name (str) -> index, for Encode; under mu_ and the GIL
};

// ProtoJson: a message in protobuf's JSON mapping with the proto field names and every field
// present, the shape `oldexctl replay` and `oldexctl events -o json` print.
std::string ProtoJson(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

// An example from Python: attribute name -> float (numeric) or str (symbolic); None or NaN is
// missing and left out.
context::Example ToExample(const py::dict& values, const std::string& label) {
  context::Example e;
  e.label = label;
  for (const auto& [k, v] : values) {
    const std::string name = py::str(k);
    if (v.is_none()) continue;
    if (py::isinstance<py::str>(v)) {
      e.values[name] = v.cast<std::string>();
    } else if (py::isinstance<py::bool_>(v)) {
      throw py::value_error("attribute '" + name + "': a bool is neither a number nor a symbol");
    } else {
      double d = 0;
      try {
        d = v.cast<double>();
      } catch (const py::cast_error&) {
        throw py::value_error("attribute '" + name + "': " + std::string(py::str(py::repr(v))) +
                              " is neither a number nor a string");
      }
      if (std::isnan(d)) continue;
      if (!std::isfinite(d)) throw py::value_error("attribute '" + name + "' is infinite");
      e.values[name] = d;
    }
  }
  return e;
}

class Delimiter {
 public:
  explicit Delimiter(const py::dict& o) : delimiter_(Options(o)) {}

  void Observe(const py::dict& values, const std::string& label) {
    context::Example e = ToExample(values, label);
    std::lock_guard lock(mu_);
    Check(delimiter_.Observe(std::move(e)));
  }
  // EndIteration: the events as JSON strings (oldex.v1.ContextEvent).
  std::vector<std::string> EndIteration() {
    std::vector<context::ContextEvent> events;
    {
      py::gil_scoped_release release;
      std::lock_guard lock(mu_);  // after the GIL goes (see Inducer::mu_)
      events = delimiter_.EndIteration();
    }
    std::vector<std::string> out;
    for (const context::ContextEvent& e : events) out.push_back(ProtoJson(context::ToProto(e)));
    return out;
  }

  py::list Contexts() const {
    std::lock_guard lock(mu_);
    py::list out;
    for (const context::Context& c : delimiter_.contexts()) {
      py::dict d;
      d["id"] = c.id;
      d["reason"] = v1::EventKind_Name(context::ToProto(c.reason));
      d["derived_from"] = c.derived_from;
      d["configuration"] = c.configuration;
      py::list spans;
      for (const context::Span& s : c.spans) spans.append(py::make_tuple(s.first, s.last));
      d["spans"] = spans;
      d["instances"] = c.instances;
      d["open"] = !c.final_tree.has_value();
      d["tolerance"] = c.tolerance;
      d["tree"] = Tree(c.final_tree ? *c.final_tree : delimiter_.CurrentTree());
      out.append(std::move(d));
    }
    return out;
  }

  // Classify: (label, context, probabilities by class name) for one example, by the current
  // context, or by `context`'s tree when given.
  // With `by_configuration`, the context is the one serving the example's configuration (the
  // sources it has values for): the current one for the current configuration, else the most
  // recently used stored one.
  py::tuple Classify(const py::dict& values, std::optional<int> context,
                     bool by_configuration) const {
    const context::Example e = ToExample(values, "");
    std::lock_guard lock(mu_);
    if (by_configuration) {
      if (context) throw py::value_error("give a context or by_configuration, not both");
      std::set<std::string> sources;
      for (const auto& [name, value] : e.values) sources.insert(context::PlaceOf(name).source);
      const context::Configuration configuration(sources.begin(), sources.end());
      context = delimiter_.ServingContext(configuration);
      if (!context) {
        std::string joined;
        for (const std::string& s : configuration) joined += (joined.empty() ? "" : " ") + s;
        throw py::value_error("no context serves the configuration {" + joined + "}");
      }
    }
    if (!context) {
      const context::ContextPrediction p = Value(delimiter_.Classify(e));
      return py::make_tuple(p.label, p.context,
                            Probabilities(delimiter_.CurrentTree(), p.prediction));
    }
    const auto& all = delimiter_.contexts();
    if (*context < 0 || *context >= static_cast<int>(all.size())) {
      throw py::value_error("no context " + std::to_string(*context) + " (there are " +
                            std::to_string(all.size()) + ")");
    }
    const context::Context& c = all[static_cast<std::size_t>(*context)];
    const iti::Tree& tree = c.final_tree ? *c.final_tree : delimiter_.CurrentTree();
    const iti::Prediction p = tree.Classify(context::InstanceUnder(tree.schema(), e));
    return py::make_tuple(tree.schema().classes().empty() ? "" : tree.schema().classes()[p.label],
                          *context, Probabilities(tree, p));
  }

  int Iteration() const {
    std::lock_guard lock(mu_);
    return delimiter_.iteration();
  }
  int CurrentContext() const {
    std::lock_guard lock(mu_);
    return delimiter_.current_context();
  }

 private:
  static py::dict Probabilities(const iti::Tree& tree, const iti::Prediction& p) {
    py::dict out;
    for (std::size_t c = 0; c < tree.schema().classes().size(); ++c) {
      out[py::str(tree.schema().classes()[c])] = p.probabilities[c];
    }
    return out;
  }

  // Options reads the Python layer's dict (already checked there).
  static context::DelimiterOptions Options(const py::dict& o) {
    context::DelimiterOptions d;
    const auto rule = context::ParseRule(o["rule"].cast<std::string>());
    if (!rule) throw py::value_error("rule: use 'evidence' or 'paper'");
    d.rule = *rule;
    d.metric = MetricOf(o["metric"].cast<std::string>());
    d.confidence = o["confidence"].cast<double>();
    d.library_size = o["library_size"].cast<int>();
    const std::string compare = o["compare"].cast<std::string>();
    if (compare != "set" && compare != "position") {
      throw py::value_error("compare '" + compare + "': use 'set' or 'position'");
    }
    d.compare =
        compare == "set" ? context::CompareMode::kAttributeSet : context::CompareMode::kByPosition;
    d.compare_depth = o["compare_depth"].cast<int>();
    d.warmup_iterations = o["warmup"].cast<int>();
    d.missing_patience = o["missing_patience"].cast<int>();
    return d;
  }

  mutable std::mutex mu_;  // as Inducer::mu_
  context::Delimiter delimiter_;
};

}  // namespace
}  // namespace oldex::python

PYBIND11_MODULE(_core, m) {
  using namespace oldex::python;
  m.doc() = "oldex's C++ core: the ITI inducer and the OLDEX delimiter (use the oldex package)";
  py::class_<Tree>(m, "Tree")
      .def("predict", &Tree::Predict, py::arg("X"))
      .def("predict_proba", &Tree::PredictProba, py::arg("X"))
      .def("nodes", &Tree::Nodes)
      .def("pruned", &Tree::Pruned)
      .def("to_text", &Tree::Text)
      .def("to_json", &Tree::Json, py::arg("indent") = 2)
      .def("to_dot", &Tree::Dot, py::arg("title") = "")
      .def_property_readonly("num_tests", [](const Tree& t) { return t.tree().num_tests(); })
      .def_property_readonly("num_leaves", [](const Tree& t) { return t.tree().num_leaves(); })
      .def_property_readonly("depth", [](const Tree& t) { return t.tree().depth(); })
      .def_property_readonly("classes", [](const Tree& t) { return t.tree().schema().classes(); })
      .def_property_readonly("attributes", [](const Tree& t) {
        std::vector<std::string> out;
        for (const auto& a : t.tree().schema().attributes()) out.push_back(a.name);
        return out;
      });
  py::class_<Inducer>(m, "Inducer")
      .def(py::init<
               const std::vector<std::pair<std::string, std::optional<std::vector<std::string>>>>&,
               std::vector<std::string>, const std::string&, bool, const std::string&,
               std::int64_t>(),
           py::arg("attributes"), py::arg("classes"), py::arg("metric"), py::arg("lazy"),
           py::arg("restructure"), py::arg("max_depth"))
      .def("add_batch", &Inducer::AddBatch, py::arg("X"), py::arg("y"))
      .def("add_attribute", &Inducer::AddAttribute, py::arg("name"), py::arg("symbols"))
      .def("add_class", &Inducer::AddClass, py::arg("name"))
      .def("add_symbol", &Inducer::AddSymbol, py::arg("attribute"), py::arg("symbol"))
      .def("reorder", &Inducer::Reorder, py::arg("classes"), py::arg("symbols"))
      .def("instances", &Inducer::Instances)
      .def("encode", &Inducer::EncodeRow, py::arg("values"))
      .def("learn_dict", &Inducer::LearnDict, py::arg("values"), py::arg("label"))
      .def("snapshot", &Inducer::Snapshot)
      .def_property_readonly("num_instances", &Inducer::NumInstances)
      .def_property_readonly("classes", &Inducer::Classes);
  py::class_<Delimiter>(m, "Delimiter")
      .def(py::init<const py::dict&>(), py::arg("options"))
      .def("observe", &Delimiter::Observe, py::arg("values"), py::arg("label"))
      .def("end_iteration", &Delimiter::EndIteration)
      .def("contexts", &Delimiter::Contexts)
      .def("classify", &Delimiter::Classify, py::arg("values"), py::arg("context") = py::none(),
           py::arg("by_configuration") = false)
      .def_property_readonly("iteration", &Delimiter::Iteration)
      .def_property_readonly("current_context", &Delimiter::CurrentContext);
}
