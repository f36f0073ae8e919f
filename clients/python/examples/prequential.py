#!/usr/bin/python3
"""Prequential evaluation of OLDEX on a recurring STAGGER stream, beside one tree that never
restarts: each example is classified before it is learnt.  Writes a plot of accuracy per
iteration with OLDEX's context changes marked (docs/python.md).

    PYTHONPATH=build/clients/python/pkg /usr/bin/python3 clients/python/examples/prequential.py \
        --oldexctl build/clients/oldexctl/oldexctl --out prequential.png
"""

import argparse
import io
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from sklearn.metrics import accuracy_score  # noqa: E402

import oldex  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--oldexctl", default="oldexctl", help="the oldexctl binary")
    parser.add_argument("--out", default="prequential.png", help="the plot to write")
    args = parser.parse_args()

    csv = subprocess.run([args.oldexctl, "stream", "stagger", "--seed", "3", "--concepts",
                          "ABCABC", "--per-concept", "40", "--chunk", "10"],
                         capture_output=True, text=True, check=True).stdout
    stream = pd.read_csv(io.StringIO(csv))
    features = ["size", "color", "shape"]

    delimiter, tree = oldex.OLDEX(), oldex.ITIClassifier()
    rows = []
    for iteration, chunk in stream.groupby("iteration", sort=False):
        X, y = chunk[features], chunk["class"].to_numpy()
        if delimiter.iteration:  # test, then train
            rows.append({"iteration": iteration,
                         "OLDEX": accuracy_score(y, delimiter.predict(X)),
                         "ITI, never restarted": accuracy_score(y, tree.predict(X))})
        events = delimiter.learn_iteration(X, y)
        tree.partial_fit(X, y, classes=["no", "yes"])
        for e in events:
            if e["kind"] != "EVENT_KIND_START":
                print(f"iteration {iteration}: {e['kind']} to context {e['to_context']}")
    scores = pd.DataFrame(rows).set_index("iteration")
    print(scores.mean().round(3).to_string())

    ax = scores.plot(marker="o", figsize=(8, 3.5), ylim=(0, 1.05), ylabel="accuracy")
    for e in delimiter.events[1:]:
        ax.axvline(e["iteration"], color="grey", linestyle=":")
    ax.set_title("STAGGER A B C A B C: OLDEX's context changes dotted")
    plt.tight_layout()
    plt.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
