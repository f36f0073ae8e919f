"""oldex.OLDEX: the same events as oldexctl replay, contexts with their trees, options and
errors."""

import io
import json
import subprocess

import pandas as pd
import pytest

import oldex


def replay_and_ours(oldexctl, csv_text, tmp_path, options, flags):
    path = tmp_path / "stream.csv"
    path.write_text(csv_text)
    done = subprocess.run([oldexctl, "replay", str(path), "--iteration", "iteration", "--label",
                           "class", "--ignore", "concept", *flags], capture_output=True,
                          text=True, check=True)
    lines = [json.loads(l) for l in done.stdout.splitlines()]
    theirs = [l["context"] for l in lines if "context" in l]
    for e in theirs:
        e.pop("iteration_name")
    frame = pd.read_csv(io.StringIO(csv_text))
    delimiter = oldex.OLDEX(**options)
    for _, it in frame.groupby("iteration", sort=False):
        delimiter.learn_iteration(it.drop(columns=["iteration", "concept", "class"]), it["class"])
    ours = [dict(e) for e in delimiter.events]
    for e in ours:
        e.pop("iteration_name")
    return delimiter, theirs, ours


def stream(oldexctl, *args):
    return subprocess.run([oldexctl, "stream", *args], capture_output=True, text=True,
                          check=True).stdout


@pytest.mark.parametrize("rule", ["evidence", "paper"])
def test_events_are_the_ones_oldexctl_replay_prints(oldexctl, tmp_path, rule):
    csv = stream(oldexctl, "stagger", "--seed", "3", "--concepts", "ABCABC", "--per-concept",
                 "40", "--chunk", "10")
    delimiter, theirs, ours = replay_and_ours(oldexctl, csv, tmp_path, {"rule": rule},
                                              ["--rule", rule])
    assert ours == theirs
    kinds = {e["kind"] for e in ours}
    assert "EVENT_KIND_DRIFT" in kinds
    if rule == "evidence":
        assert "EVENT_KIND_RECURRENCE" in kinds  # STAGGER's concepts come back
        assert all("evidence" in e for e in ours if e["kind"] == "EVENT_KIND_DRIFT")


def test_numeric_streams_and_options_match_too(oldexctl, tmp_path):
    csv = stream(oldexctl, "agrawal", "--seed", "2", "--functions", "1", "3", "1",
                 "--per-concept", "600", "--chunk", "100")
    _, theirs, ours = replay_and_ours(oldexctl, csv, tmp_path,
                                      {"confidence": 0.995, "library_size": 2},
                                      ["--confidence", "0.995", "--library-size", "2"])
    assert ours == theirs and len(ours) >= 2


def test_contexts_carry_spans_and_trees_and_classify_by_context(oldexctl):
    csv = stream(oldexctl, "stagger", "--seed", "1", "--concepts", "AB", "--per-concept", "60",
                 "--chunk", "10")
    frame = pd.read_csv(io.StringIO(csv))
    d = oldex.OLDEX()
    for _, it in frame.groupby("iteration", sort=False):
        d.learn_iteration(it[["size", "color", "shape"]], it["class"])
    contexts = d.contexts
    assert len(contexts) == 2 and d.current_context == 1 and d.iteration == 12
    assert contexts[0]["spans"][0][0] == 1 and not contexts[0]["open"] and contexts[1]["open"]
    assert contexts[1]["reason"] == "EVENT_KIND_DRIFT"
    assert isinstance(contexts[0]["tree"], oldex.Tree)
    # Concept A = small and red; B = green or circle.
    x = {"size": "large", "color": "green", "shape": "square"}
    assert d.predict_one(x, context=0) == "no"
    assert d.predict_one(x) == "yes"
    assert list(d.predict(pd.DataFrame([x]), context=1)) == ["yes"]
    assert set(d.predict_proba_one(x)) == {"no", "yes"}


def test_bad_options_and_examples_raise_clearly():
    with pytest.raises(ValueError, match="rule='median'"):
        oldex.OLDEX(rule="median")
    with pytest.raises(ValueError, match=r"confidence=1.5: it must be in \(0.5, 1\)"):
        oldex.OLDEX(confidence=1.5)
    with pytest.raises(ValueError, match=r"warmup=-1: it must be a whole number in \[0, ∞\]"):
        oldex.OLDEX(warmup=-1)
    with pytest.raises(ValueError, match=r"library_size=1001"):
        oldex.OLDEX(library_size=1001)
    with pytest.raises(ValueError, match="compare='tree'"):
        oldex.OLDEX(compare="tree")
    d = oldex.OLDEX()
    with pytest.raises(ValueError, match="the label is missing"):
        d.learn_one({"a": 1.0}, None)
    d.learn_one({"a": 1.0}, "x")
    with pytest.raises(ValueError, match="'a'"):
        d.learn_one({"a": "red"}, "x")  # a was numeric
    with pytest.raises(ValueError, match="X has 2 rows but y has 1"):
        d.learn_iteration([{"a": 1.0}, {"a": 2.0}], ["x"])
    with pytest.raises(RuntimeError, match="no iteration has ended yet"):
        oldex.OLDEX().predict_one({"a": 1.0})


def test_by_configuration_picks_the_context_of_the_examples_sources():
    d = oldex.OLDEX()
    rows = lambda with_b: [dict({"a_01": float(i)}, **({"b_01": float(i % 2)} if with_b else {}))
                           for i in range(20)]
    labels = ["hi" if i >= 10 else "lo" for i in range(20)]
    for _ in range(3):
        d.learn_iteration(rows(True), labels)
    events = d.learn_iteration(rows(False), labels)  # source b is lost
    assert events[0]["kind"] == "EVENT_KIND_CONFIGURATION" and d.current_context == 1
    assert d._classify({"a_01": 15.0, "b_01": 1.0}, None, True)[1] == 0
    assert d._classify({"a_01": 15.0}, None, True)[1] == 1
    assert d.predict_one({"a_01": 15.0, "b_01": 1.0}, by_configuration=True) == "hi"
    with pytest.raises(ValueError, match=r"no context serves the configuration \{c\}"):
        d.predict_one({"c": 1.0}, by_configuration=True)
    with pytest.raises(ValueError, match="not both"):
        d.predict_one({"a_01": 1.0}, context=0, by_configuration=True)
