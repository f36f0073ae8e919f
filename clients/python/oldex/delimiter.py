"""OLDEX: the on-line context delimiter over iterations of examples (docs/oldex.md)."""

import json

import numpy as np

from . import _core
from ._encoding import is_missing
from .tree import Tree

_RULES = ("evidence", "paper")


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
    ``old_tests``, ``new_tests`` and, for the evidence rule, ``evidence``).
    """

    def __init__(self, rule="evidence", confidence=0.99, library_size=8, warmup=3,
                 compare="set", compare_depth=-1, missing_patience=1, metric="ks"):
        if rule not in _RULES:
            raise ValueError(f"rule={rule!r}: use one of {_RULES}")
        if not 0.5 < confidence < 1:
            raise ValueError(f"confidence={confidence}: it must be in (0.5, 1)")
        for name, value in (("library_size", library_size), ("warmup", warmup),
                            ("missing_patience", missing_patience)):
            if int(value) != value or value < 1:
                raise ValueError(f"{name}={value}: it must be a whole number >= 1")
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

    def predict_one(self, x, context=None):
        """The label for one example, by the current context's tree or by ``context``'s."""
        return self._core.classify({str(k): _plain(v) for k, v in x.items()}, context)[0]

    def predict_proba_one(self, x, context=None):
        """{class: probability} for one example."""
        return self._core.classify({str(k): _plain(v) for k, v in x.items()}, context)[2]

    def predict(self, X, context=None):
        """Labels for many examples (a DataFrame or a sequence of dicts)."""
        return np.array([self.predict_one(x, context) for x in _rows(X)], dtype=object)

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
