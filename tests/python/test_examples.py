"""The examples docs/python.md shows run and say what the page says they say."""

import os
import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "clients" / "python" / "examples"


def test_the_prequential_example_marks_the_context_changes_and_writes_its_plot(tmp_path,
                                                                              oldexctl):
    out = tmp_path / "prequential.png"
    done = subprocess.run([sys.executable, str(EXAMPLES / "prequential.py"), "--oldexctl",
                           oldexctl, "--out", str(out)], capture_output=True, text=True,
                          env=dict(os.environ), check=False)
    assert done.returncode == 0, done.stderr
    assert "iteration 13: EVENT_KIND_RECURRENCE to context 0" in done.stdout
    assert out.stat().st_size > 10_000
    accuracy = dict(line.rsplit(None, 1) for line in done.stdout.splitlines()
                    if line.startswith(("OLDEX ", "ITI")))
    assert float(accuracy["OLDEX"]) > float(accuracy["ITI, never restarted"])


def test_the_paper_walkthrough_finds_the_lost_elbow_and_the_nearest_context(oldexctl):
    done = subprocess.run([sys.executable, str(EXAMPLES / "paper_walkthrough.py"), "--oldexctl",
                           oldexctl], capture_output=True, text=True, env=dict(os.environ),
                          check=False)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "900 sequences, 9 behaviours, 20 repetitions, 30 angle attributes" in out
    assert "repetition 10: EVENT_KIND_CONFIGURATION" in out and "lost theta3" in out
    assert "joints theta2, repetitions 10-19" in out
    # Repetition-0 performances are classified best by the first context (the nearest in time).
    shares = {int(line.split("by context ")[1].split(":")[0]): float(line.rsplit(" ", 1)[1][:-1])
              for line in out.splitlines() if line.startswith("fresh performances, joints "
                                                              "theta2 theta3")}
    assert shares[0] == max(shares.values()) and shares[0] > 90
