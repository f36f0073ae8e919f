"""oldex: an exact incremental decision tree (ITI) and on-line context models (OLDEX).

    from oldex import ITIClassifier, OLDEX, Client

- ``ITIClassifier`` — a scikit-learn estimator whose ``partial_fit`` (and River-style
  ``learn_one``) gives exactly the tree ``fit`` gives on the same rows, in any chunking.
- ``OLDEX`` — the context delimiter of Zurn, Motai & Vento over iterations of examples.
- ``Client`` — the oldex classification server over gRPC (``sequence`` makes a
  JointSequence, ``ServerError`` is what a failed call raises).
- ``oldex.v1`` — the server's protobuf messages and gRPC stubs.

The names load on first use, so ``import oldex.v1`` on a robot host does not load
scikit-learn.  docs/python.md is the guide.
"""

__all__ = ["ITIClassifier", "OLDEX", "Tree", "Client", "ServerError", "sequence"]

_WHERE = {
    "ITIClassifier": "oldex.estimator",
    "Tree": "oldex.tree",
    "OLDEX": "oldex.delimiter",
    "Client": "oldex.client",
    "ServerError": "oldex.client",
    "sequence": "oldex.client",
}


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module 'oldex' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
