"""ITIClassifier: the exact incremental decision tree as a scikit-learn estimator."""

import math

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_array, check_is_fitted, column_or_1d

from . import _core
from ._encoding import Column, Schema, encode_frame, frame_columns, frame_symbols, is_missing
from .tree import Tree

_METRICS = ("ks", "gain", "gain-ratio")
_RESTRUCTURE = ("rebuild", "adaptive", "transpose")


def _is_frame(X):
    return hasattr(X, "columns") and hasattr(X, "dtypes") and hasattr(X, "iloc")


class ITIClassifier(ClassifierMixin, BaseEstimator):
    """ITI (Utgoff, Berkman & Clouse 1997): a decision tree kept up to date incrementally.

    The tree is a function of the rows learnt, whatever their order and chunking: ``fit(X, y)``,
    ``partial_fit`` over any split of the same rows, and a ``learn_one`` loop give the same
    tree (``tree_``), test for test and count for count.

    Parameters
    ----------
    metric : {"ks", "gain", "gain-ratio"}, default "ks"
        How a node chooses its test: ITI 3.10's Kolmogorov–Smirnov distance, information gain
        or gain ratio (docs/iti.md).
    lazy : bool, default False
        Restructure only when the tree is read; the tree read is the same.
    restructure : {"rebuild", "adaptive", "transpose"}, default "rebuild"
        How a node gets a new best test; the same tree, different cost.
    prune : bool, default False
        Classify with the virtually pruned view (MDL, docs/iti.md#virtual-pruning): subtrees
        that do not pay for themselves answer as leaves; the full tree is kept.
    max_depth : int, default 100
        Nodes at this depth (the root's is 0) are leaves, pure or not; above it the tree is
        ITI's, and exact (docs/iti.md#depth-limit).  From 1 to 1000.

    Data: numpy arrays are numeric; a pandas DataFrame's categorical, object and string
    columns are symbolic. NaN (or None) is a missing value: it fails every test. A symbol
    unseen in training is missing when classifying. ``learn_one`` takes a dict; a key that is
    absent is missing, and a new key adds an attribute.
    """

    def __init__(self, metric="ks", lazy=False, restructure="rebuild", prune=False,
                 max_depth=100):
        self.metric = metric
        self.lazy = lazy
        self.restructure = restructure
        self.prune = prune
        self.max_depth = max_depth

    # ---- learning -------------------------------------------------------------------------

    def fit(self, X, y):
        """Build the tree on X, y from scratch.  On an error the model is unchanged."""
        return self._commit(self._staged()._learn(X, y, classes=None, first=True))

    def partial_fit(self, X, y, classes=None):
        """Add rows to the tree.  The first call needs every class (``classes=``) unless its
        ``y`` has them all; a later label outside them is an error."""
        if not hasattr(self, "_schema"):
            return self._commit(self._staged()._learn(X, y, classes=classes, first=True))
        if classes is not None:
            known = {str(c) for c in self.classes_}
            extra = [c for c in classes if str(c) not in known]
            if extra:
                raise ValueError(f"classes= {list(classes)} differs from the first call's "
                                 f"{list(self.classes_)}")
        return self._learn(X, y, classes=classes, first=False)

    def learn_one(self, x, y):
        """Learn one row (River's protocol): ``x`` maps attribute names to values (a number,
        a string for a symbolic attribute, None for missing).  New classes and attributes
        join as they arrive."""
        if not isinstance(x, dict):
            raise TypeError(f"learn_one takes a dict of attribute -> value, not {type(x).__name__}")
        # The per-row path: a known class and nothing new in the row is one call into the core.
        schema = self.__dict__.get("_schema")
        label = schema.core_index.get(str(y)) if schema is not None else None
        if label is None or y is None or not y == y or not self._inducer.learn_dict(x, label):
            self._learn_one_growing(x, y)
        self._cache.tree = None  # _stale(), inline
        return self

    def _learn_one_growing(self, x, y):
        """learn_one for a row that brings a new class, attribute or symbol (or a bad label)."""
        if is_missing(y):
            raise ValueError("the label is missing (None or NaN)")
        if not hasattr(self, "_schema"):
            self._start(columns=[], classes=np.asarray([y]), named_by_dicts=True)
        self._grow_for(x, y)
        if not self._inducer.learn_dict(x, self._schema.core_index[str(y)]):
            raise AssertionError(f"the schema did not grow for {x!r}")

    def _grow_for(self, x, y):
        """Adds the attributes, symbols and class that row `x` with label `y` brings."""
        schema = self._schema
        for name, v in x.items():
            name = str(name)
            if name in schema.by_name or is_missing(v):
                continue
            # The kind comes from the first value: a string or a bool is symbolic (as a
            # DataFrame's object and bool columns are), a number numeric.
            symbolic = isinstance(v, (str, bool, np.bool_))
            self._inducer.add_attribute(name, [] if symbolic else None)  # the core first
            column = Column(name, symbolic)
            schema.columns.append(column)
            schema.by_name[name] = column
            self._names_changed()
        symbols = {}
        for name, v in x.items():
            col = schema.by_name.get(str(name))
            if col is not None and col.symbolic and not is_missing(v):
                symbols.setdefault(col.name, set()).add(str(v))
        self._grow(symbols, [y] if str(y) not in schema.core_index else None)

    # ---- classifying ----------------------------------------------------------------------

    def predict(self, X):
        """The class of the largest share at each row's leaf (ties: the earlier class of
        ``classes_``), so that it is the argmax of ``predict_proba``."""
        check_is_fitted(self, "_schema")
        if not self._schema.same_order:
            return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
        # classes_ in the core's order: the core's own label is that argmax, without the
        # probabilities.
        return self.classes_[self._view().predict(self._encode(X, reset=False))]

    def predict_proba(self, X):
        """Class shares at the leaf each row reaches (uniform at an empty leaf), in
        ``classes_`` order."""
        check_is_fitted(self, "_schema")
        matrix = self._encode(X, reset=False)
        core = self._view().predict_proba(matrix)
        out = np.empty_like(core)
        out[:, self._schema.order] = core
        return out

    def predict_one(self, x):
        proba = self.predict_proba_one(x)
        return max(proba, key=lambda c: (proba[c], -self._position(c)))

    def predict_proba_one(self, x):
        """{class: probability} for one row given as a dict."""
        check_is_fitted(self, "_schema")
        core = self._view().predict_proba(self._inducer.encode(x))[0]
        return {self.classes_[self._schema.order[i]]: float(p) for i, p in enumerate(core)}

    @property
    def tree_(self):
        """The tree (an ``oldex.Tree``); with ``prune=True`` its pruned nodes are marked."""
        check_is_fitted(self, "_schema")
        return Tree(self._view())

    @property
    def n_instances_(self):
        check_is_fitted(self, "_schema")
        return self._inducer.num_instances

    # ---- scikit-learn plumbing ------------------------------------------------------------

    def _more_tags(self):
        return {"allow_nan": True}

    def __getstate__(self):
        # The core is not picklable: its stored instances are, and rebuilding the tree from
        # them is exact.
        state = dict(super().__getstate__())
        inducer = state.pop("_inducer", None)
        state.pop("_cache", None)
        if inducer is not None:
            state["_instances"] = inducer.instances()
        return state

    def __setstate__(self, state):
        state = dict(state)
        state.setdefault("max_depth", 100)  # a model pickled before max_depth existed
        instances = state.pop("_instances", None)
        super().__setstate__(state)
        if instances is not None:
            self._make_inducer()
            if len(instances[1]):
                self._inducer.add_batch(*instances)
        self._cache = _Cache()

    # ---- internals ------------------------------------------------------------------------

    def _check_params(self):
        if self.metric not in _METRICS:
            raise ValueError(f"metric={self.metric!r}: use one of {_METRICS}")
        if self.restructure not in _RESTRUCTURE:
            raise ValueError(f"restructure={self.restructure!r}: use one of {_RESTRUCTURE}")
        if (not isinstance(self.max_depth, (int, np.integer)) or isinstance(self.max_depth, bool)
                or not 1 <= self.max_depth <= 1000):
            raise ValueError(f"max_depth={self.max_depth!r}: use a whole number from 1 to 1000")

    def _forget(self):
        for name in ("_schema", "_inducer", "_cache", "_named_by_dicts", "classes_",
                     "n_features_in_", "feature_names_in_"):
            self.__dict__.pop(name, None)

    def _start(self, columns, classes, named_by_dicts=False):
        self._check_params()
        self._named_by_dicts = named_by_dicts
        self._schema = Schema(columns, classes)
        self._make_inducer()
        self.classes_ = self._schema.classes
        self._cache = _Cache()
        self._names_changed()

    def _make_inducer(self):
        s = self._schema
        self._inducer = _core.Inducer(s.attribute_specs(), list(s.core_classes), self.metric,
                                      bool(self.lazy), self.restructure, int(self.max_depth))

    def _names_changed(self):
        # feature_names_in_ as scikit-learn sets it: from a DataFrame's columns
        # (_check_feature_names) or, here, from learn_one's dict keys; learn_one's new keys
        # join it either way.
        self.n_features_in_ = len(self._schema.columns)
        if self._named_by_dicts or hasattr(self, "feature_names_in_"):
            self.feature_names_in_ = np.array([c.name for c in self._schema.columns],
                                              dtype=object)

    def _position(self, label):
        return int(np.flatnonzero(self.classes_ == label)[0])

    def _stale(self):
        self._cache.tree = None

    def _view(self):
        if self._cache.tree is None:
            tree = self._inducer.snapshot()
            self._cache.tree = tree.pruned() if self.prune else tree
        return self._cache.tree

    def _labels(self, y, n):
        y = check_array(y, ensure_2d=False, dtype=None, input_name="y")
        y = column_or_1d(y, warn=True)
        if len(y) != n:
            raise ValueError(f"X has {n} rows but y has {len(y)} labels")
        check_classification_targets(y)
        return y

    def _learn(self, X, y, classes, first):
        if y is None:
            raise ValueError(f"{type(self).__name__} requires y to be passed, but the target y "
                             "is None")
        if first:
            self._check_params()
            if _is_frame(X):
                self._check_feature_names(X, reset=True)
                kinds = frame_columns(X)
                columns = [Column(n, s, frame_symbols(X, j) if s else ())
                           for j, (n, s) in enumerate(kinds)]
                n = len(X)
                if n == 0:
                    raise ValueError("Found array with 0 sample(s) while a minimum of 1 is "
                                     "required.")
            else:
                X = self._validate_data(X, dtype=np.float64, force_all_finite="allow-nan",
                                        reset=True)
                columns = [Column(f"x{j}", False) for j in range(X.shape[1])]
                n = X.shape[0]
            y = self._labels(y, n)
            all_classes = np.unique(y) if classes is None else np.unique(np.asarray(classes))
            self._start(columns, all_classes)
            matrix = X if not _is_frame(X) else encode_frame(X, self._schema, _unreachable)
        else:
            check_is_fitted(self, "_schema")
            if _is_frame(X):
                self._check_feature_names(X, reset=False)
                self._check_n_features(X, reset=False)
                y = self._labels(y, len(X))
                labels = self._schema.labels(y)  # an unknown class fails before any change
                encode_frame(X, self._schema, lambda col, v: math.nan)  # so does a bad value
                grown = {c.name: frame_symbols(X, j) for j, c in enumerate(self._schema.columns)
                         if c.symbolic}
                self._grow(grown, None)
                self._inducer.add_batch(encode_frame(X, self._schema, _unreachable), labels)
                self._stale()
                return self
            else:
                matrix = self._encode(X, reset=False)
                y = self._labels(y, matrix.shape[0])
        self._inducer.add_batch(np.ascontiguousarray(matrix), self._schema.labels(y))
        self._stale()
        return self

    def _staged(self):
        """A new, unfitted estimator with this one's parameters: a first call learns into it
        and ``_commit`` takes its state only when it succeeded."""
        return type(self)(**self.get_params(deep=False))

    def _commit(self, staged):
        params = self.get_params(deep=False)
        self._forget()
        self.__dict__.update({k: v for k, v in staged.__dict__.items() if k not in params})
        return self

    def _encode(self, X, reset):
        if _is_frame(X):
            self._check_feature_names(X, reset=reset)
            self._check_n_features(X, reset=reset)
            return encode_frame(X, self._schema, lambda col, v: math.nan)
        X = self._validate_data(X, dtype=np.float64, force_all_finite="allow-nan", reset=reset)
        if any(c.symbolic for c in self._schema.columns):
            raise ValueError("the model has symbolic attributes: give X as a pandas DataFrame")
        return np.ascontiguousarray(X)

    def _grow(self, symbols, classes):
        """Adds the symbols ({column: set of str}) and classes the schema lacks; where a new
        name sorts before a known one, the core rebuilds under the sorted orders (exact).  The
        core changes first, so a refusal leaves the Python side as it was."""
        schema, reorder = self._schema, False
        merged_symbols = {}
        for name, values in symbols.items():
            col = schema.by_name[name]
            new = sorted(set(values) - set(col.symbols))
            if new:
                reorder = reorder or bool(col.symbols and new[0] < col.symbols[-1])
                merged_symbols[name] = (new, sorted(col.symbols + new))
        merged_classes, added = None, []
        if classes is not None:
            merged_classes = merge_classes(schema.classes, classes)
            known = set(schema.core_classes)
            added = sorted({str(c) for c in merged_classes} - known)
            reorder = reorder or bool(schema.core_classes and added and
                                      added[0] < schema.core_classes[-1])
        if reorder:
            core_classes = sorted(str(c) for c in (merged_classes if merged_classes is not None
                                                    else schema.classes))
            self._inducer.reorder(core_classes, {
                c.name: merged_symbols[c.name][1] if c.name in merged_symbols else list(c.symbols)
                for c in schema.columns if c.symbolic})
        else:
            for name, (new, _) in merged_symbols.items():
                for v in new:
                    self._inducer.add_symbol(name, v)
            for c in added:
                self._inducer.add_class(c)
        for name, (_, merged) in merged_symbols.items():
            col = schema.by_name[name]
            col.symbols = merged
            col.index = {v: i for i, v in enumerate(merged)}
        if merged_classes is not None:
            schema.set_classes(merged_classes)
            self.classes_ = schema.classes
        if list(self._inducer.classes) != schema.core_classes:
            raise AssertionError(f"the core's classes {self._inducer.classes} are not "
                                 f"{schema.core_classes}")


def merge_classes(known, new):
    """The classes `known` and `new` together, one per printed name (the core's identity of a
    class), sorted as scikit-learn's classes_ are: a numpy array of one kind when the labels
    are all numbers or all strings, else an object array in name order."""
    by_name = {str(c): c for c in known}
    for c in new:
        by_name.setdefault(str(c), c)
    values = list(by_name.values())
    numbers = all(isinstance(v, (int, float, np.integer, np.floating)) and
                  not isinstance(v, (bool, np.bool_)) for v in values)
    strings = all(isinstance(v, (str, np.str_)) for v in values)
    if numbers or strings:
        arr = np.unique(np.asarray(values))
        if len(arr) == len(values):
            return arr
    return np.array(sorted(values, key=str), dtype=object)


class _Cache:
    """The tree read since the last change.  Held by reference, so reading it (predict) does
    not change the estimator's __dict__, as scikit-learn requires."""

    def __init__(self):
        self.tree = None


def _unreachable(column, value):
    raise AssertionError(f"symbol {value!r} of {column.name!r} was not added first")
