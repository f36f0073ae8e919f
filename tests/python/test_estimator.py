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
    order = np.argsort(X["colour"].fillna("~").to_numpy() == "blue", kind="stable")[::-1]
    X, y = X.iloc[order].reset_index(drop=True), y[order]  # "blue" rows first, "green" later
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
    row = X.iloc[0].to_dict()
    assert stream.predict_one(row) == whole.predict(X.iloc[:1])[0]
    proba = stream.predict_proba_one(row)
    assert set(proba) == {"no", "yes"} and math.isclose(sum(proba.values()), 1)
    # A key that is absent is missing, one the model never saw is ignored.
    assert stream.predict_one({"b": 9.5, "unheard": 1}) in ("no", "yes")


def test_frames_keep_their_names_and_an_unseen_symbol_is_missing():
    X, y = mixed_frame()
    clf = oldex.ITIClassifier().fit(X, y)
    assert list(clf.feature_names_in_) == ["a", "colour", "shape", "b"]
    assert clf.n_features_in_ == 4
    tested = clf.tree_.tested_attributes()
    assert "colour" in tested and "a" in tested
    unseen = X.iloc[:5].copy()
    unseen["colour"] = "violet"
    assert len(clf.predict(unseen)) == 5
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
    with pytest.raises(ValueError, match="infinity"):
        oldex.ITIClassifier().fit(pd.DataFrame({"a": [1.0, math.inf], "s": ["x", "y"]}), [0, 1])
    assert clf.tree_ == before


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
