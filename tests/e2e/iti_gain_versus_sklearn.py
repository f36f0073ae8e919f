#!/usr/bin/python3
"""ITI's gain metric checked against an independent implementation: scikit-learn's entropy tree.

On data without ties (continuous attributes, every value distinct), `oldexctl iti --metric
gain` and `DecisionTreeClassifier(criterion="entropy")` must choose the same attribute and the
same cut (both take the midpoint between adjacent values) at the root and at its two children,
and our merit must equal scikit-learn's impurity decrease (both in bits).  Several seeds, two to
four classes, three to six attributes, labels from a noisy rule so that the trees are not
trivial.  Deeper nodes are not compared: with few instances, equal merits get likely, and the
two break them differently (we by attribute name, scikit-learn at random).

Usage: iti_gain_versus_sklearn.py OLDEXCTL SCRATCH_DIR
Exit 0 when every case agrees, 1 (naming the case and the node) when one does not.
"""
import json
import os
import subprocess
import sys

import numpy as np
from sklearn.tree import DecisionTreeClassifier


def make_data(seed):
    rng = np.random.default_rng(seed)
    n = 300 + 50 * (seed % 5)
    d = 3 + seed % 4
    k = 2 + seed % 3
    # scikit-learn works on float32 values: give it and us the same ones.
    x = (rng.normal(size=(n, d)) * rng.uniform(0.5, 3, size=d)).astype(np.float32)
    w = rng.normal(size=d)
    score = x.astype(np.float64) @ w + 0.5 * np.sin(3 * x[:, 0])
    edges = np.quantile(score, np.linspace(0, 1, k + 1)[1:-1])
    y = np.searchsorted(edges, score)
    flip = rng.random(n) < 0.1
    y[flip] = rng.integers(0, k, size=flip.sum())
    assert all(len(np.unique(x[:, j])) == n for j in range(d)), "a tie in the data"
    return x.astype(np.float64), y


def write_csv(path, x, y):
    with open(path, "w") as f:
        f.write(",".join([f"f{j}" for j in range(x.shape[1])] + ["label"]) + "\n")
        for row, c in zip(x, y):
            f.write(",".join(repr(float(v)) for v in row) + f",c{c}\n")


def ours(oldexctl, path):
    out = subprocess.run([oldexctl, "iti", path, "--metric", "gain", "--tree-out", "-",
                          "--format", "json", "-q"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["root"]


def compare(case, mine, tree, node, depth, failures):
    """Compares our node `mine` with scikit-learn's node `node` down to `depth` more levels."""
    sk_leaf = tree.children_left[node] == -1
    if "leaf" in mine or sk_leaf:
        if ("leaf" in mine) != sk_leaf:
            failures.append(f"{case}: one tree has a leaf where the other has a test")
        return
    attribute = f"f{tree.feature[node]}"
    if mine["attribute"] != attribute:
        failures.append(f"{case}: we test {mine['attribute']} < {mine['cut']}, "
                        f"scikit-learn {attribute} <= {tree.threshold[node]}")
        return
    if abs(mine["cut"] - tree.threshold[node]) > 1e-12 * max(1.0, abs(mine["cut"])):
        failures.append(f"{case}: cut {mine['cut']!r} against {tree.threshold[node]!r}")
    n = tree.weighted_n_node_samples
    left, right = tree.children_left[node], tree.children_right[node]
    gain = tree.impurity[node] - (n[left] * tree.impurity[left] +
                                  n[right] * tree.impurity[right]) / n[node]
    if abs(mine["merit"] - gain) > 1e-9:
        failures.append(f"{case}: merit {mine['merit']!r} against scikit-learn's gain {gain!r}")
    if depth > 0:
        compare(case + " true", mine["true"], tree, left, depth - 1, failures)
        compare(case + " false", mine["false"], tree, right, depth - 1, failures)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    oldexctl, scratch = sys.argv[1], sys.argv[2]
    os.makedirs(scratch, exist_ok=True)
    failures = []
    for seed in range(12):
        x, y = make_data(seed)
        path = os.path.join(scratch, f"gain_{seed}.csv")
        write_csv(path, x, y)
        sk = DecisionTreeClassifier(criterion="entropy", random_state=seed).fit(x, y).tree_
        compare(f"seed {seed} ({x.shape[0]}x{x.shape[1]}, {len(set(y))} classes) root",
                ours(oldexctl, path), sk, 0, 1, failures)
    for f in failures:
        print("FAIL", f)
    print(f"{12 - len({f.split(' root')[0] for f in failures})} of 12 datasets agree with "
          "scikit-learn at the root and its children")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
