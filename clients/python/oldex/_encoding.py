"""How rows become the C++ core's float matrices, and how the schema grows.

A numeric value crosses as itself, a symbolic one as the index of its symbol, a missing one
(NaN, None, pandas' NA) as NaN.  Classes and each attribute's symbols are kept sorted by name
(Python's string order, which is UTF-8 byte order, as oldexctl's data reader sorts them): the
tree depends on these orders where merits tie, so a sorted order makes the tree a function of
the rows alone, whichever chunk brought a name first.
"""

import math

import numpy as np


def is_missing(v):
    if v is None:
        return True
    try:
        return bool(v != v)  # NaN, pandas.NA (whose != is NA: bool() raises)
    except TypeError:
        return True


class Column:
    """One attribute: its name, its kind and, when symbolic, its sorted symbols."""

    def __init__(self, name, symbolic, symbols=()):
        self.name = name
        self.symbolic = symbolic
        self.symbols = sorted(symbols)
        self.index = {s: i for i, s in enumerate(self.symbols)}

    def spec(self):
        return (self.name, list(self.symbols) if self.symbolic else None)


class Schema:
    """The attributes and classes of one model, mirrored in Python.

    ``classes`` are the labels as given (sorted as numpy sorts them, scikit-learn's
    ``classes_``); the core knows them as ``str(label)``, sorted by that name.  ``order[i]`` is
    the position in ``classes`` of the core's class i.
    """

    def __init__(self, columns, classes):
        self.columns = list(columns)
        self.by_name = {c.name: c for c in self.columns}
        self.set_classes(classes)

    def set_classes(self, classes):
        self.classes = np.asarray(classes)
        names = [str(c) for c in self.classes]
        if len(set(names)) != len(names):
            raise ValueError(f"two classes print the same name: {names}")
        self.core_classes = sorted(names)
        position = {n: i for i, n in enumerate(names)}
        self.order = np.array([position[n] for n in self.core_classes], dtype=np.intp)
        self.same_order = bool(np.array_equal(self.order, np.arange(len(names))))
        self.core_index = {n: i for i, n in enumerate(self.core_classes)}

    def attribute_specs(self):
        return [c.spec() for c in self.columns]

    def labels(self, y):
        """The core's class index of each label; ValueError for a label it does not know."""
        out = np.empty(len(y), dtype=np.uint32)
        for i, label in enumerate(y):
            at = self.core_index.get(str(label))
            if at is None:
                raise ValueError(
                    f"label {label!r} (row {i}) is not one of the classes {list(self.classes)}; "
                    "give every class to the first partial_fit with classes=")
            out[i] = at
        return out


def frame_columns(frame):
    """(name, symbolic) for each column of a pandas DataFrame, by position: categorical,
    object, string and boolean columns are symbolic, numeric ones numeric."""
    import pandas as pd

    out = []
    for name, dtype in zip(frame.columns, frame.dtypes):
        numeric = pd.api.types.is_numeric_dtype(dtype) and not pd.api.types.is_bool_dtype(dtype)
        out.append((str(name), not numeric))
    return out


def frame_symbols(frame, j):
    """The distinct present values of the frame's column at position j, as strings."""
    return {str(v) for v in frame.iloc[:, j] if not is_missing(v)}


def encode_frame(frame, schema, unknown_symbol):
    """A DataFrame as the core's matrix under `schema`, its columns taken by position (the
    caller has checked them against the schema).  `unknown_symbol(column, value)` is called
    for a symbol the schema lacks and returns its value (NaN: missing)."""
    n = len(frame)
    out = np.empty((n, len(schema.columns)), dtype=np.float64)
    for j, col in enumerate(schema.columns):
        values = frame.iloc[:, j]
        if not col.symbolic:
            try:  # a nullable column's pandas.NA is missing
                out[:, j] = values.to_numpy(dtype=np.float64, na_value=np.nan)
            except (TypeError, ValueError) as e:
                raise ValueError(f"column {col.name!r} is numeric in the model: {e}") from None
            continue
        for i, v in enumerate(values):
            if is_missing(v):
                out[i, j] = math.nan
            else:
                at = col.index.get(str(v))
                out[i, j] = at if at is not None else unknown_symbol(col, str(v))
    if np.isinf(out).any():
        raise ValueError("X contains infinity (NaN is a missing value; infinity is not)")
    return out
