#!/usr/bin/python3
"""A walk through the paper's data (Zurn, Motai & Vento) from Python, as a notebook would
take it, cell by cell (docs/python.md, "The paper's data").

    PYTHONPATH=build/clients/python/pkg /usr/bin/python3 \
        clients/python/examples/paper_walkthrough.py --oldexctl build/clients/oldexctl/oldexctl

1. The data: nine behaviours over 20 repetitions of the imitation game, Table I's error
   accumulating, both robots losing the elbow (theta3) at repetition 10 (`oldexctl simulate`).
2. ITI trained on the intact repetitions, tested on the same repetitions of an independent
   run (the paper's §5.4 trains and tests on all of them).
3. OLDEX over the repetitions: each one is an iteration; the lost elbow is a configuration
   event, and each context keeps its own tree.
4. Fresh performances classified by each context of their configuration.
"""

import argparse
import io
import subprocess

import pandas as pd
from sklearn.metrics import accuracy_score

import oldex

NOT_ANGLES = ["repetition", "robot", "simulated", "behavior"]


def simulate(oldexctl, *flags):
    out = subprocess.run([oldexctl, "simulate", *flags], capture_output=True, text=True,
                         check=True).stdout
    return pd.read_csv(io.StringIO(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oldexctl", default="oldexctl", help="the oldexctl binary")
    args = ap.parse_args()

    # 1. The data.
    run = simulate(args.oldexctl, "--seed", "1", "--break-at", "10", "--broken", "both")
    test = simulate(args.oldexctl, "--seed", "1001")
    angles = [c for c in run.columns if c not in NOT_ANGLES]
    print(f"{len(run)} sequences, {run['behavior'].nunique()} behaviours, "
          f"{run['repetition'].nunique()} repetitions, {len(angles)} angle attributes")

    # 2. ITI on the intact repetitions (the lost elbow's angles are missing after 10).
    intact = run[run["repetition"] < 10]
    tree = oldex.ITIClassifier().fit(intact[angles], intact["behavior"])
    same = test[test["repetition"] < 10]
    accuracy = accuracy_score(same["behavior"], tree.predict(same[angles]))
    print(f"ITI on repetitions 0-9: {tree.tree_.num_tests} tests; on repetitions 0-9 of an "
          f"independent run: {accuracy:.1%}")
    print("its root tests", tree.tree_.nodes[0]["test"])

    # 3. OLDEX, one iteration per repetition.
    delimiter = oldex.OLDEX()
    for repetition, performed in run.groupby("repetition"):
        # A NaN angle is left out of its example: a lost joint is absent from the iteration.
        for event in delimiter.learn_iteration(performed[angles], performed["behavior"]):
            if event["kind"] != "EVENT_KIND_START":
                lost = sorted({a.split("_")[0] for a in event["removed_attributes"]})
                print(f"repetition {repetition}: {event['kind']} to context "
                      f"{event['to_context']}" + (f", lost {', '.join(lost)}" if lost else ""))
    for c in delimiter.contexts:
        spans = ", ".join(f"{first - 1}-{last - 1}" for first, last in c["spans"])
        print(f"context {c['id']}: {c['reason']}, joints {' '.join(c['configuration'])}, "
              f"repetitions {spans}, {c['instances']} instances, {c['tree'].num_tests} tests")

    # 4. Fresh performances (repetition 0: no drift yet), by every context of their
    #    configuration: the context closest to them in time classifies them best (Fig. 10's
    #    out-of-context effect).
    fresh = simulate(args.oldexctl, "--seed", "99", "--repetitions", "1", "--instances", "3")
    theta2 = [c for c in angles if c.startswith("theta2")]
    for c in delimiter.contexts:
        columns = angles if "theta3" in c["configuration"] else theta2
        right = accuracy_score(fresh["behavior"], delimiter.predict(fresh[columns], c["id"]))
        print(f"fresh performances, joints {' '.join(c['configuration'])}, by context "
              f"{c['id']}: {right:.1%}")


if __name__ == "__main__":
    main()
