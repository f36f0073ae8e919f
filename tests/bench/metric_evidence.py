#!/usr/bin/python3
"""Which metric should ITI choose tests by?  Accuracy and tree size of `oldexctl iti` with each
metric (ks, gain, gain-ratio), full tree and virtually pruned view, on a stated benchmark set:

  scikit-learn's bundled sets   iris, wine, breast_cancer, digits
  the paper's data              `oldexctl simulate` (nine behaviours, Table I drift), seed 1..
  the benchmark streams         one concept each of `oldexctl stream` (agrawal F1..F10 with 5 %
                                noise, sea, hyperplane, rbf with 2 and 5 classes)

Each set is split 70/30 at random, `--splits` times (seeds 0..), and the mean test accuracy and
mean number of tests are printed per metric, then the mean over the sets and how many sets each
metric wins (ties shared).  docs/iti.md#the-default-metric keeps the table this prints.

usage: metric_evidence.py [--build DIR] [--splits N] [--quick]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
from sklearn import datasets

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
METRICS = ["ks", "gain", "gain-ratio"]


def write_csv(path, names, x, y):
    with open(path, "w") as f:
        f.write(",".join(names + ["label"]) + "\n")
        for row, c in zip(x, y):
            f.write(",".join(row) + f",{c}\n")


def split_rows(rows, seed):
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(rows))
    cut = int(0.7 * len(rows))
    return [rows[i] for i in order[:cut]], [rows[i] for i in order[cut:]]


def sklearn_sets():
    for name in ["iris", "wine", "breast_cancer", "digits"]:
        d = getattr(datasets, "load_" + name)()
        names = [f"a{j}" for j in range(d.data.shape[1])]
        rows = [([repr(float(v)) for v in x], f"c{c}") for x, c in zip(d.data, d.target)]
        yield name, names, rows


def csv_set(text, drop, label):
    """Rows of a CSV text without the columns `drop`, with `label` as the class."""
    lines = text.strip().split("\n")
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if h not in drop and h != label]
    li = header.index(label)
    rows = []
    for line in lines[1:]:
        f = line.split(",")
        rows.append(([f[i] for i in keep], f[li]))
    return [header[i] for i in keep], rows


def generated_sets(oldexctl, quick):
    out = subprocess.run([oldexctl, "simulate", "--seed", "1"], check=True,
                         capture_output=True, text=True).stdout
    names, rows = csv_set(out, {"repetition", "robot", "simulated"}, "behavior")
    yield "paper (simulate)", names, rows
    streams = [("agrawal F%d" % f, ["agrawal", "--functions", str(f), "--noise", "0.05"])
               for f in (range(1, 11) if not quick else [1, 5])]
    streams += [("sea", ["sea", "--thresholds", "8", "--noise", "0.1"]),
                ("hyperplane", ["hyperplane", "--concepts", "A", "--noise", "0.05"]),
                ("rbf 2 classes", ["rbf", "--concepts", "A", "--speed", "0"]),
                ("rbf 5 classes", ["rbf", "--concepts", "A", "--speed", "0", "--classes", "5"])]
    n = 1000 if quick else 3000
    for name, args in streams:
        out = subprocess.run([oldexctl, "stream"] + args + ["--per-concept", str(n), "--chunk",
                                                            str(n), "--seed", "1"],
                             check=True, capture_output=True, text=True).stdout
        names, rows = csv_set(out, {"iteration", "concept"}, "class")
        yield name, names, rows


def run(oldexctl, train, test, metric, prune):
    # ITI's trees as deep as oldexctl grows them: gain ratio's chains pass the default limit.
    args = [oldexctl, "iti", train, "--test", test, "--metric", metric, "--max-depth", "1000"]
    if prune:
        args.append("--prune")
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    acc = float(re.search(r"^accuracy: ([0-9.]+)%", out, re.M).group(1))
    size = re.search(r"^pruned view: (\d+) tests" if prune else r"^tree: (\d+) tests", out, re.M)
    return acc, int(size.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--splits", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="fewer and smaller sets (a smoke test)")
    a = ap.parse_args()
    oldexctl = os.path.join(a.build, "clients", "oldexctl", "oldexctl")
    if not os.access(oldexctl, os.X_OK):
        sys.exit(f"metric_evidence.py: no {oldexctl}; build first (or pass --build DIR)")
    splits = 2 if a.quick else a.splits
    columns = [(m, p) for p in (False, True) for m in METRICS]
    head = " ".join(f"{m + (' pruned' if p else ''):>17}" for m, p in columns)
    print(f"{'set':<18} {'rows':>5}  {head}   (accuracy % / tests, mean of {splits} splits)")
    table = []
    with tempfile.TemporaryDirectory() as tmp:
        sets = list(sklearn_sets()) + list(generated_sets(oldexctl, a.quick))
        for name, names, rows in sets:
            cells = {c: [] for c in columns}
            for seed in range(splits):
                train, test = split_rows(rows, seed)
                tr, te = os.path.join(tmp, "train.csv"), os.path.join(tmp, "test.csv")
                write_csv(tr, names, [r for r, _ in train], [c for _, c in train])
                write_csv(te, names, [r for r, _ in test], [c for _, c in test])
                for c in columns:
                    cells[c].append(run(oldexctl, tr, te, *c))
            means = {c: (np.mean([x for x, _ in v]), np.mean([s for _, s in v]))
                     for c, v in cells.items()}
            table.append((name, means))
            line = " ".join(f"{means[c][0]:>9.1f} / {means[c][1]:>5.0f}" for c in columns)
            print(f"{name:<18} {len(rows):>5}  {line}", flush=True)
    print()
    for prune in (False, True):
        label = "pruned view" if prune else "full tree"
        best = {m: 0.0 for m in METRICS}
        for _, means in table:
            top = max(means[(m, prune)][0] for m in METRICS)
            winners = [m for m in METRICS if means[(m, prune)][0] >= top - 0.05]
            for m in winners:
                best[m] += 1 / len(winners)
        mean = {m: np.mean([means[(m, prune)][0] for _, means in table]) for m in METRICS}
        print(f"{label}: mean accuracy " +
              ", ".join(f"{m} {mean[m]:.2f}%" for m in METRICS) + "; sets won " +
              ", ".join(f"{m} {best[m]:.1f}" for m in METRICS) + f" of {len(table)}")


if __name__ == "__main__":
    main()
