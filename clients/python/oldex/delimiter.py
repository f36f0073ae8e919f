"""OLDEX: the on-line context delimiter over iterations of examples (docs/oldex.md)."""

import json

import numpy as np

from . import _core
from ._encoding import is_missing
from .tree import Tree

_RULES = ("evidence", "paper")
_COMPARE = ("set", "position")
_METRICS = ("ks", "gain", "gain-ratio")


class OLDEX:
    """Delimits contexts in a stream of iterations and keeps one model per context.

    Each iteration's examples arrive with ``learn_one`` (then ``end_iteration()``) or all at
    once with ``learn_iteration(X, y)``.  Attribute names of the form ``<source>_<digits>``
    are frames of one source (``theta3_07``: joint theta3, frame 7); a configuration is the
    set of sources present.  The options are those of ``oldexctl replay``:

    rule : "evidence" (default) or "paper"
        evidence: a drift is a significant rise of the current context's test-then-train
        error (Fisher's exact test at ``confidence``), and a drift re-uses a stored context
        that fits.  paper: the set of attributes the tree tests changes (Algorithm 4).
    confidence : float in (0.5, 1), default 0.99 (evidence)
    library_size : int >= 1, default 8 — stored contexts per configuration (evidence)
    warmup : int >= 1, default 3 — iterations a context absorbs before the paper's rule compares
    compare : "set" (default) or "position" — what the paper's rule compares
    compare_depth : int, default -1 — decision-node depth the paper's rule compares (-1: all)
    missing_patience : int >= 1, default 1 — iterations a source may be absent before it is lost
    metric : "ks" (default), "gain" or "gain-ratio" — the trees' test metric

    ``events`` are dicts in the shape ``oldexctl replay`` prints (oldex.v1.ContextEvent in
    protobuf's JSON mapping: ``iteration``, ``kind`` such as ``"EVENT_KIND_DRIFT"``,
    ``from_context``, ``to_context``, ``removed_attributes``, ``added_attributes``,
    ``old_tests``, ``new_tests`` and, for the evidence rule, ``evidence``; ``iteration_name``
    is empty: replay fills it with the CSV's name of the iteration).

    None and NaN are missing values.  oldexctl also reads "?" and "" in a CSV as missing: read
    such a file with ``pandas.read_csv(path, na_values="?")`` to give OLDEX the same data.  A
    bad example raises and is not kept; the iteration's examples before it stay observed.
    """

    def __init__(self, rule="evidence", confidence=0.99, library_size=8, warmup=3,
                 compare="set", compare_depth=-1, missing_patience=1, metric="ks"):
        # The ranges `oldexctl replay` accepts.
        for name, value, allowed in (("rule", rule, _RULES), ("compare", compare, _COMPARE),
                                     ("metric", metric, _METRICS)):
            if value not in allowed:
                raise ValueError(f"{name}={value!r}: use one of {allowed}")
        if not 0.5 < confidence < 1:
            raise ValueError(f"confidence={confidence}: it must be in (0.5, 1)")
        for name, value, low, high in (("library_size", library_size, 1, 1000),
                                       ("warmup", warmup, 0, None),
                                       ("compare_depth", compare_depth, -1, 1000),
                                       ("missing_patience", missing_patience, 1, None)):
            if int(value) != value or value < low or (high is not None and value > high):
                raise ValueError(f"{name}={value}: it must be a whole number in [{low}, "
                                 f"{high if high is not None else '∞'}]")
        self.options = {"rule": rule, "confidence": float(confidence),
                        "library_size": int(library_size), "warmup": int(warmup),
                        "compare": compare, "compare_depth": int(compare_depth),
                        "missing_patience": int(missing_patience), "metric": metric}
        self._core = _core.Delimiter(self.options)
        self.events = []

    # ---- learning -------------------------------------------------------------------------

    def learn_one(self, x, y):
        """Add one example (a dict attribute -> number, string or None) to this iteration."""
        if not isinstance(x, dict):
            raise TypeError(f"learn_one takes a dict of attribute -> value, not {type(x).__name__}")
        if is_missing(y) or str(y) == "":
            raise ValueError("the label is missing")
        self._core.observe({str(k): _plain(v) for k, v in x.items()}, str(y))
        return self

    def end_iteration(self):
        """Decide on this iteration's examples; returns the events it caused (none or one)."""
        new = [json.loads(e) for e in self._core.end_iteration()]
        self.events.extend(new)
        return new

    def learn_iteration(self, X, y):
        """One whole iteration: X a DataFrame (columns are attribute names) or a sequence of
        dicts, y its labels.  Returns the events, as ``end_iteration``."""
        rows = _rows(X)
        labels = list(y)
        if len(rows) != len(labels):
            raise ValueError(f"X has {len(rows)} rows but y has {len(labels)} labels")
        for x, label in zip(rows, labels):
            self.learn_one(x, label)
        return self.end_iteration()

    # ---- what it found --------------------------------------------------------------------

    @property
    def contexts(self):
        """One dict per context: ``id``, ``reason`` (the event kind that opened it),
        ``derived_from``, ``configuration`` (its sources), ``spans`` ([(first, last)]
        iterations), ``instances``, ``open``, ``tolerance`` and ``tree`` (an oldex.Tree: its
        final tree, or the current one while it is open)."""
        out = self._core.contexts()
        for c in out:
            c["tree"] = Tree(c["tree"])
        return out

    @property
    def iteration(self):
        """Iterations ended so far."""
        return self._core.iteration

    @property
    def current_context(self):
        """The current context's id (-1 before the first iteration)."""
        return self._core.current_context

    def predict_one(self, x, context=None, by_configuration=False):
        """The label for one example: by the current context's tree, by ``context``'s, or
        (``by_configuration=True``) by the context serving the example's configuration (the
        current one for the current configuration, else the most recently used one)."""
        return self._classify(x, context, by_configuration)[0]

    def predict_proba_one(self, x, context=None, by_configuration=False):
        """{class: probability} for one example, chosen as ``predict_one`` chooses."""
        return self._classify(x, context, by_configuration)[2]

    def predict(self, X, context=None, by_configuration=False):
        """Labels for many examples (a DataFrame or a sequence of dicts)."""
        return np.array([self.predict_one(x, context, by_configuration) for x in _rows(X)],
                        dtype=object)

    def _classify(self, x, context, by_configuration):
        return self._core.classify({str(k): _plain(v) for k, v in x.items()}, context,
                                   by_configuration)

    def __repr__(self):
        return (f"<oldex.OLDEX rule={self.options['rule']}: {self.iteration} iterations, "
                f"{len(self._core.contexts())} contexts>")


def _plain(v):
    """A value as the core takes it: float, str or None."""
    if is_missing(v):
        return None
    if isinstance(v, (str, np.str_)):
        return str(v)
    if isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{v!r}: a bool is neither a number nor a symbol")
    return float(v)


def _rows(X):
    if hasattr(X, "to_dict") and hasattr(X, "columns"):
        return X.to_dict(orient="records")
    return [dict(x) for x in X]
