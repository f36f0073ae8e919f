#!/usr/bin/python3
"""The Python package's cost beside the C++ it wraps, in the same run (docs/python.md).

    PYTHONPATH=build/clients/python/pkg /usr/bin/python3 tests/bench/python_versus.py \
        --oldexctl build/clients/oldexctl/oldexctl --data build/tests/bench/data/paper100000.csv

- fit: ITIClassifier.fit on the CSV's rows (numpy) against `oldexctl iti CSV` (reading the
  file included, so the ratio is an upper bound on the binding's cost);
- predict: ITIClassifier.predict on all the rows against the core's own classification loop
  (oldex._core.Tree.predict on the same matrix);
- learn_one: per call, against the core adding the same single row (Inducer.add_batch), both
  lazy (restructuring deferred, as the tree is not read), so the difference is the binding's.
Each figure is the best of --repeat runs.
"""

import argparse
import os
import subprocess
import time

import numpy as np

import oldex
from oldex import _core


def best(repeat, fn):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oldexctl", required=True)
    ap.add_argument("--data", required=True, help="a CSV with a header and the label last")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stream", type=int, default=5000, help="rows for the learn_one figures")
    args = ap.parse_args()

    raw = np.genfromtxt(args.data, delimiter=",", dtype=str, skip_header=1)
    X, y = raw[:, :-1].astype(np.float64), raw[:, -1]
    print(f"{os.path.basename(args.data)}: {X.shape[0]} rows x {X.shape[1]} attributes")

    cli = best(args.repeat, lambda: subprocess.run([args.oldexctl, "iti", args.data, "-q"],
                                                   check=True, capture_output=True))
    clf = oldex.ITIClassifier()
    fit = best(args.repeat, lambda: clf.fit(X, y))
    print(f"fit          {fit:8.3f} s   oldexctl iti {cli:8.3f} s   ratio {fit / cli:5.2f}")

    core_tree = clf._view()
    matrix = np.ascontiguousarray(X)
    loop = best(args.repeat, lambda: core_tree.predict(matrix))
    pred = best(args.repeat, lambda: clf.predict(X))
    print(f"predict      {pred:8.3f} s   core loop    {loop:8.3f} s   ratio {pred / loop:5.2f}"
          f"   ({len(X)} rows)")

    n = min(args.stream, len(X))
    rows = [{f"x{j}": float(v) for j, v in enumerate(X[i])} for i in range(n)]

    # Both start from the same first 100 rows in one batch (so every class is known and neither
    # rebuilds), then take one row per call.
    def python_loop():
        s = oldex.ITIClassifier(lazy=True).partial_fit(X[:100], y[:100], classes=classes)
        for r, label in zip(rows[100:], y[100:n]):
            s.learn_one(r, label)

    classes = sorted(set(y))
    index = {c: i for i, c in enumerate(classes)}
    singles = [(X[i:i + 1].copy(), np.array([index[y[i]]], dtype=np.uint32)) for i in range(n)]

    def core_loop():
        inducer = _core.Inducer([(f"x{j}", None) for j in range(X.shape[1])], classes, "ks",
                                True, "rebuild")
        inducer.add_batch(X[:100], np.array([index[c] for c in y[:100]], dtype=np.uint32))
        for xi, yi in singles[100:]:
            inducer.add_batch(xi, yi)

    one = best(args.repeat, python_loop) / (n - 100)
    core_one = best(args.repeat, core_loop) / (n - 100)
    print(f"learn_one    {one * 1e6:8.1f} us  core add     {core_one * 1e6:8.1f} us  "
          f"overhead {(one - core_one) * 1e6:6.1f} us per call   ({n} rows)")


if __name__ == "__main__":
    main()
