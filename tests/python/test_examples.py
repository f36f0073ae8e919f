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
