"""oldex.ITIClassifier: scikit-learn's estimator checks, exactness across chunkings and against
oldexctl, pandas data, River-style streaming, pickling and errors."""

import json
import math
import pickle
import subprocess

import numpy as np
import pandas as pd
import pytest
from sklearn.datasets import load_iris, make_classification
from sklearn.utils.estimator_checks import check_estimator

import oldex


@pytest.mark.parametrize("params", [{}, {"prune": True}, {"metric": "gain", "lazy": True},
                                    {"restructure": "transpose"}])
def test_passes_every_scikit_learn_estimator_check(params):
    check_estimator(oldex.ITIClassifier(**params))


def mixed_frame(n=300, seed=4):
    """Numeric, symbolic (object and categorical) columns with missing values, and a label
    that depends on both kinds."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=n)
    colour = rng.choice(["red", "green", "blue", "teal"], size=n).astype(object)
    shape = pd.Categorical(rng.choice(["round", "square"], size=n))
    b = rng.uniform(0, 10, size=n)
    y = np.where((a > 0) & (colour != "blue") | (b > 8), "yes", "no")
    a[rng.random(n) < 0.05] = np.nan
    colour[rng.random(n) < 0.05] = None
    return pd.DataFrame({"a": a, "colour": colour, "shape": shape, "b": b}), y


def test_partial_fit_in_any_chunks_gives_the_tree_fit_gives():
    X, y = mixed_frame()
    whole = oldex.ITIClassifier().fit(X, y)
    for size in (1, 7, 64):
        part = oldex.ITIClassifier()
        for i in range(0, len(X), size):
            part.partial_fit(X.iloc[i:i + size], y[i:i + size], classes=["no", "yes"])
        assert part.tree_.to_json() == whole.tree_.to_json(), size
    assert whole.tree_.num_tests > 3


def test_symbols_that_arrive_late_and_sort_first_keep_the_tree_exact():
    X, y = mixed_frame(seed=9)
    # "teal" rows first: "blue", "green" and "red" arrive later and sort before it, so the core
    # rebuilds under the sorted order.
    order = np.argsort(X["colour"].fillna("~").to_numpy() != "teal", kind="stable")
    X, y = X.iloc[order].reset_index(drop=True), y[order]
    assert set(X["colour"][:50].dropna()) == {"teal"}
    whole = oldex.ITIClassifier().fit(X, y)
    part = oldex.ITIClassifier()
    for i in range(0, len(X), 50):
        part.partial_fit(X.iloc[i:i + 50], y[i:i + 50], classes=["no", "yes"])
    assert part.tree_ == whole.tree_


def test_the_tree_is_the_one_oldexctl_iti_builds_incrementally(tmp_path, oldexctl):
    X, y = mixed_frame()
    csv = tmp_path / "data.csv"
    frame = X.copy()
    frame["label"] = y
    frame.to_csv(csv, index=False, na_rep="?")
    done = subprocess.run([oldexctl, "iti", str(csv), "--incremental", "--chunk", "13", "-q",
                           "--tree-out", "-", "--format", "json"], capture_output=True,
                          text=True, check=True)
    ours = oldex.ITIClassifier().fit(X, y)
    assert json.loads(done.stdout) == ours.tree_.to_dict()


def test_a_learn_one_loop_gives_the_tree_fit_gives_and_predicts_one_row():
    X, y = mixed_frame()
    whole = oldex.ITIClassifier().fit(X, y)
    stream = oldex.ITIClassifier()
    for row, label in zip(X.to_dict(orient="records"), y):
        stream.learn_one(row, label)
    assert stream.tree_ == whole.tree_
    for i in range(0, 300, 37):
        row = X.iloc[i].to_dict()
        assert stream.predict_one(row) == whole.predict(X.iloc[i:i + 1])[0]
        proba = stream.predict_proba_one(row)
        assert proba == pytest.approx(dict(zip(whole.classes_,
                                               whole.predict_proba(X.iloc[i:i + 1])[0])))
    # A key that is absent is missing, one the model never saw is ignored.
    missing = X.iloc[:1].copy()
    missing[["a", "colour", "shape"]] = np.nan
    assert stream.predict_proba_one({"b": 9.5, "unheard": 1}) == pytest.approx(dict(zip(
        whole.classes_, whole.predict_proba(missing.assign(b=9.5))[0])))


def test_frames_keep_their_names_and_an_unseen_symbol_is_missing():
    X, y = mixed_frame()
    clf = oldex.ITIClassifier().fit(X, y)
    assert list(clf.feature_names_in_) == ["a", "colour", "shape", "b"]
    assert clf.n_features_in_ == 4
    tested = clf.tree_.tested_attributes()
    assert "colour" in tested and "a" in tested
    unseen, as_missing = X.iloc[:40].copy(), X.iloc[:40].copy()
    unseen["colour"] = "violet"
    as_missing["colour"] = None
    np.testing.assert_array_equal(clf.predict_proba(unseen), clf.predict_proba(as_missing))
    with pytest.raises(ValueError, match="feature names"):
        clf.predict(X[["b", "a", "colour", "shape"]])


def test_numpy_missing_values_and_the_score_of_a_clean_problem():
    X, y = make_classification(n_samples=400, n_features=6, random_state=0)
    clf = oldex.ITIClassifier().fit(X[:300], y[:300])
    assert clf.score(X[300:], y[300:]) > 0.8
    X_missing = X.copy()
    X_missing[::3, 0] = np.nan
    assert oldex.ITIClassifier().fit(X_missing, y).score(X_missing, y) > 0.95
    assert not hasattr(clf, "feature_names_in_")


def test_pickling_round_trips_the_tree_and_learning_goes_on_exactly():
    X, y = mixed_frame()
    clf = oldex.ITIClassifier(metric="gain").partial_fit(X[:200], y[:200], classes=["no", "yes"])
    back = pickle.loads(pickle.dumps(clf))
    assert back.tree_ == clf.tree_
    assert back.get_params() == clf.get_params()
    back.partial_fit(X[200:], y[200:])
    assert back.tree_ == oldex.ITIClassifier(metric="gain").fit(X, y).tree_


def test_bad_input_raises_with_a_clear_message_and_keeps_the_model():
    X, y = load_iris(return_X_y=True)
    clf = oldex.ITIClassifier().partial_fit(X[:100], y[:100], classes=[0, 1, 2])
    before = clf.tree_
    with pytest.raises(ValueError, match="X has 150 rows but y has 149"):
        oldex.ITIClassifier().fit(X, y[:-1])
    with pytest.raises(ValueError, match="NaN"):
        oldex.ITIClassifier().fit(X, np.where(np.arange(150) == 3, np.nan, y))
    with pytest.raises(ValueError, match="expecting 4 features"):
        clf.partial_fit(X[:10, :3], y[:10])
    fresh = oldex.ITIClassifier().partial_fit(X[:50], y[:50])  # only class 0 so far
    with pytest.raises(ValueError, match="label 1 .* is not one of the classes"):
        fresh.partial_fit(X[50:60], y[50:60])
    with pytest.raises(ValueError, match="metric='entropy'"):
        oldex.ITIClassifier(metric="entropy").fit(X, y)
    for bad in (0, 1001, 2.5, True):
        with pytest.raises(ValueError, match=f"max_depth={bad!r}: use a whole number"):
            oldex.ITIClassifier(max_depth=bad).fit(X, y)
    with pytest.raises(ValueError, match="infinity"):
        oldex.ITIClassifier().fit(pd.DataFrame({"a": [1.0, math.inf], "s": ["x", "y"]}), [0, 1])
    assert clf.tree_ == before


def test_max_depth_stops_the_tree_there_and_partial_fit_agrees():
    X, y = mixed_frame(n=600, seed=11)
    full = oldex.ITIClassifier().fit(X, y)
    assert full.tree_.depth > 2
    limited = oldex.ITIClassifier(max_depth=2).fit(X, y)
    assert limited.tree_.depth == 2 and limited.tree_.num_tests < full.tree_.num_tests
    part = oldex.ITIClassifier(max_depth=2)
    for i in range(0, len(X), 37):
        part.partial_fit(X.iloc[i:i + 37], y[i:i + 37], classes=["no", "yes"])
    assert part.tree_ == limited.tree_
    back = pickle.loads(pickle.dumps(limited))
    assert back.tree_ == limited.tree_ and back.get_params()["max_depth"] == 2
    # Symbols that arrive late and sort first make the core rebuild: with the limit too.
    order = np.argsort(X["colour"].fillna("~").to_numpy() != "teal", kind="stable")
    X, y = X.iloc[order].reset_index(drop=True), y[order]
    late = oldex.ITIClassifier(max_depth=2)
    for i in range(0, len(X), 50):
        late.partial_fit(X.iloc[i:i + 50], y[i:i + 50], classes=["no", "yes"])
    assert late.tree_ == oldex.ITIClassifier(max_depth=2).fit(X, y).tree_
    assert late.tree_.depth == 2
    # A model pickled before max_depth existed loads with the default.
    state = limited.__getstate__()
    del state["max_depth"]
    old = oldex.ITIClassifier.__new__(oldex.ITIClassifier)
    old.__setstate__(state)
    assert old.max_depth == 100 and old.tree_.depth > 2


def test_a_failed_fit_keeps_the_model_it_had():
    X, y = mixed_frame()
    clf = oldex.ITIClassifier().fit(X, y)
    before = clf.tree_
    with pytest.raises(ValueError, match="infinity"):
        clf.fit(X.assign(b=np.where(np.arange(len(X)) == 5, np.inf, X["b"])), y)
    assert clf.tree_ == before and clf.n_instances_ == len(X)
    fresh = oldex.ITIClassifier()
    with pytest.raises(ValueError, match="label 2"):
        fresh.partial_fit(X[:3], [0, 1, 2], classes=[0, 1])
    assert not hasattr(fresh, "classes_")
    fresh.partial_fit(X[:3], [0, 1, 2], classes=[0, 1, 2])  # the corrected retry


def test_classes_are_one_per_printed_name_and_keep_their_type():
    s = oldex.ITIClassifier()
    s.learn_one({"a": 1.0}, 1)
    s.learn_one({"a": 2.0}, 1.0)  # prints "1.0": a class of its own
    assert [str(c) for c in s.classes_] == ["1", "1.0"]
    assert set(s.predict_proba_one({"a": 2.0})) == {1, 1.0} or len(s.predict_proba_one(
        {"a": 2.0})) == 2
    mixed = oldex.ITIClassifier()
    mixed.learn_one({"a": 1.0}, 0)
    mixed.learn_one({"a": 2.0}, "b")
    assert list(mixed.classes_) == [0, "b"] and mixed.predict_one({"a": 1.0}) == 0


def test_learn_one_takes_any_missing_value_bools_and_new_keys_after_a_frame_fit():
    X, y = mixed_frame()
    clf = oldex.ITIClassifier().fit(X.assign(flag=X["b"] > 5), y)
    assert clf.tree_.nodes and clf.predict_one({"a": 1.0, "flag": True}) in ("no", "yes")
    for missing in (np.float32("nan"), pd.NA, None, float("nan")):
        clf.learn_one({"a": missing, "colour": missing, "b": 9.0, "flag": False}, "yes")
    clf.learn_one({"a": 0.5, "z": 3.0}, "no")  # a new attribute joins feature_names_in_
    assert list(clf.feature_names_in_) == ["a", "colour", "shape", "b", "flag", "z"]
    assert len(clf.predict(X.assign(flag=True, z=1.0))) == len(X)
    with pytest.raises(ValueError, match="empty"):
        clf.learn_one({"": 1.0}, "no")
    assert clf.n_features_in_ == 6  # the refused name left nothing behind
    with pytest.raises(ValueError, match="'b' is numeric; got 'x'"):
        clf.learn_one({"b": "x"}, "no")


def test_nullable_frame_columns_read_pandas_na_as_missing():
    frame = pd.DataFrame({"i": pd.array([1, None, 3, 4], dtype="Int64"), "s": ["a", "b", None, "a"]})
    clf = oldex.ITIClassifier().fit(frame, ["p", "q", "p", "q"])
    assert clf.n_instances_ == 4


def test_the_tree_renders_as_text_json_dot_and_svg():
    X, y = load_iris(return_X_y=True, as_frame=True)
    tree = oldex.ITIClassifier().fit(X, y).tree_
    assert tree.to_text().startswith("classes: 0 1 2\n")
    root = tree.nodes[0]
    assert not root["leaf"] and root["counts"] == [50, 50, 50]
    assert root["test"].startswith(root["attribute"])
    assert "digraph" in tree.to_dot()
    assert "<svg" in tree._repr_svg_()
    assert tree.to_dict()["classes"] == ["0", "1", "2"]
    assert tree.pruned().num_tests == tree.num_tests  # the view marks; the tree stays whole
