import numpy as np
import pytest

import ospace_lib
from ospace_lib import GroupDetector
from ospace_lib.groups import labels_to_groups
from ospace_lib.beyond.affinity import FEATURES, AffinityDetector, average_link, pair_features, pair_targets
from ospace_lib.datasets import seq_split
from ospace_lib.metrics import f1_at


def test_pair_features_do_not_depend_on_where_the_room_is(cocktail, rng):
    f = cocktail.frames[40]
    X, i, j = pair_features(f.xy, f.yaw)
    assert X.shape == (f.n_people * (f.n_people - 1) // 2, len(FEATURES))
    assert np.array_equal(i, np.triu_indices(f.n_people, 1)[0])
    a = 1.1
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    X2, _, _ = pair_features(f.xy @ R.T + [40.0, -7.0], f.yaw + a)
    assert np.allclose(X, X2, atol=1e-6)


def test_pair_targets_follow_the_annotated_groups(cocktail):
    f = next(f for f in cocktail.frames if len(f.conversational_groups) >= 2)
    y = pair_targets(f)
    lab = f.group_labels()
    i, j = np.triu_indices(f.n_people, 1)
    pos = {int(p): k for k, p in enumerate(f.ids)}
    expected = sum(len([m for m in g if m in pos]) * (len([m for m in g if m in pos]) - 1) // 2
                   for g in f.conversational_groups)
    assert y.sum() == expected
    assert all(lab[a] == lab[b] for a, b in zip(i[y == 1], j[y == 1]))


def test_average_link_cuts_at_the_threshold():
    # people 0,1,2 together, 3,4 together, 5 alone
    P = np.full((6, 6), 0.05)
    for g in ([0, 1, 2], [3, 4]):
        P[np.ix_(g, g)] = 0.9
    prob = P[np.triu_indices(6, 1)]
    lab = average_link(6, prob, 0.5)
    assert lab.tolist() == [0, 0, 0, 1, 1, 2]
    assert average_link(6, prob, 0.95).tolist() == list(range(6))
    assert set(average_link(6, prob, 0.01).tolist()) == {0}
    with pytest.raises(ValueError, match="6 people need 15"):
        average_link(6, prob[:-1], 0.5)


@pytest.fixture(scope="module")
def small_affinity(cocktail):
    s = seq_split(len(cocktail))
    return AffinityDetector(max_iter=60).fit(cocktail.frames[s["train"]], cocktail.frames[s["val"]])


def test_affinity_detector_learns_cocktail_party(small_affinity, cocktail):
    s = seq_split(len(cocktail))
    val = cocktail.frames[s["val"]]
    truth = [f.groups for f in val]
    # the cut was tuned on the validation frames: each T's threshold is its best in the tuning table
    for T, table in small_affinity.history["tuning"].items():
        assert table[str(small_affinity.thresholds_[T])] == max(table.values())
    # far above chance and near GCFF (0.848 on all frames) on frames it was not trained on
    assert f1_at(truth, small_affinity.predict_frames(val), "2/3") > 0.8
    assert f1_at(truth, small_affinity.predict_frames(val, T="1"), "1") > 0.5


def test_affinity_detection_and_checkpoint(small_affinity, cocktail, tmp_path):
    f = cocktail.frames[-3]
    d = small_affinity.predict(f.xy, f.yaw)
    aff = d.extras["affinity"]
    assert aff.shape == (f.n_people, f.n_people) and np.allclose(aff, aff.T) and np.all(np.diag(aff) == 1)
    i, j = np.triu_indices(f.n_people, 1)
    assert np.array_equal(aff[i, j], small_affinity.pair_probabilities(f.xy, f.yaw))
    # members of one group hold more affinity with each other than with the rest
    for g in d.groups:
        out = np.setdiff1d(np.arange(f.n_people), g)
        inside = aff[np.ix_(g, g)][np.triu_indices(len(g), 1)].mean()
        assert len(out) == 0 or inside > aff[np.ix_(g, out)].mean()
    path = small_affinity.save(tmp_path / "aff.npz")
    again = AffinityDetector.load(path)
    assert again.thresholds_ == small_affinity.thresholds_ and again.history == small_affinity.history
    assert np.array_equal(again.pair_probabilities(f.xy, f.yaw), small_affinity.pair_probabilities(f.xy, f.yaw))
    assert again.classifier_ is None          # no estimator is stored: the trees are flat arrays
    with pytest.raises(ValueError, match="no threshold for T='1/2'|T must be"):
        small_affinity.T = "1/2"


def test_deprecated_names_still_work_for_one_release(small_affinity, cocktail):
    f = cocktail.frames[-3]
    with pytest.warns(DeprecationWarning, match="det.T = T"):
        assert small_affinity.use_threshold("1") is small_affinity
    assert small_affinity.T == "1"
    small_affinity.T = "2/3"
    with pytest.warns(DeprecationWarning, match="predict_labels"):
        part = small_affinity.predict_labels(f.xy, f.yaw)
    d = small_affinity.predict(f.xy, f.yaw)
    assert labels_to_groups(f.ids, part) == d.id_groups(f.ids)
    with pytest.warns(DeprecationWarning, match="predict_frames"):
        assert small_affinity.predict_groups(f) == d.id_groups(f.ids)
    with pytest.warns(DeprecationWarning, match="ospace_lib.pretrained"):
        old = GroupDetector.pretrained()
    assert isinstance(old, AffinityDetector)
    with pytest.raises(ValueError, match="kind must be one of"):
        GroupDetector.pretrained(kind="mystery")
    with pytest.warns(DeprecationWarning, match=r"ospace_lib.pretrained\('anyroom'\)"):
        assert type(GroupDetector.pretrained("anyroom")) is type(GroupDetector.pretrained("heatmap"))


def test_unfitted_and_degenerate_inputs():
    det = AffinityDetector()
    with pytest.raises(RuntimeError, match="not fitted"):
        det.predict(np.zeros((2, 2)), np.zeros(2))
    X, i, j = pair_features(np.zeros((1, 2)), np.zeros(1))
    assert X.shape == (0, len(FEATURES)) and len(i) == 0


def test_committed_affinity_detector_beats_gcff_on_the_papers_test_frames(cocktail):
    det = ospace_lib.pretrained()          # the default: the put-forward pair detector
    assert isinstance(det, AffinityDetector)
    s = seq_split(len(cocktail))
    test = cocktail.frames[s["test"]]
    truth = [f.groups for f in test]
    from ospace_lib.baselines.gcff import GCFF

    gcff = GCFF.for_dataset(cocktail).predict_frames(test)
    for T in ("2/3", "1"):
        assert f1_at(truth, det.predict_frames(test, T=T), T) >= f1_at(truth, gcff, T)


def test_cli_predicts_with_an_affinity_checkpoint(small_affinity, cocktail, tmp_path):
    from ospace_lib.cli import main
    from ospace_lib.predictions import score_prediction_file

    ckpt = small_affinity.save(tmp_path / "aff.npz")
    out = tmp_path / "aff.jsonl"
    assert main(["predict", "--method", "model", "--model", str(ckpt), "--data", "CocktailParty",
                 "--out", str(out), "--tuned-for", "1"]) == 0
    s = seq_split(len(cocktail))
    res = score_prediction_file(cocktail, out, s["val"])
    val = cocktail.frames[s["val"]]
    expected = f1_at([f.groups for f in val], small_affinity.predict_frames(val, T="1"), "1")
    assert res["T=1"]["f1"] == pytest.approx(expected)


def test_average_link_agrees_with_scipy(rng):
    from scipy.cluster.hierarchy import fcluster, linkage

    for n in (2, 5, 9, 18):
        for _ in range(20):
            prob = rng.uniform(0, 1, n * (n - 1) // 2)
            thr = rng.uniform(0.2, 0.8)
            ours = average_link(n, prob, thr)
            # scipy: condensed distances 1 - p, merged while the average distance is below 1 - thr
            theirs = fcluster(linkage(1 - prob, method="average"), t=1 - thr, criterion="distance")
            same_ours = ours[:, None] == ours[None, :]
            same_theirs = theirs[:, None] == theirs[None, :]
            assert np.array_equal(same_ours, same_theirs)


def test_flat_forest_matches_sklearn(small_affinity, cocktail):
    import warnings

    X = np.vstack([pair_features(f.xy, f.yaw)[0] for f in cocktail.frames[::40]])
    ours = small_affinity._forest.predict_proba1(X)
    theirs = small_affinity.classifier_.predict_proba(X)[:, 1]
    assert np.allclose(ours, theirs, rtol=0, atol=1e-12)
    far = X[:1].copy()
    far[0, 0] = 1e6                      # two people a thousand kilometres apart
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = small_affinity._forest.predict_proba1(far)
    assert 0.0 <= p[0] < 0.5
    with pytest.raises(ValueError, match="finite"):
        small_affinity._forest.predict_proba1(np.full_like(far, np.nan))


def test_both_tree_walks_reach_the_same_leaves(cocktail):
    """A small frame descends in numpy, a large one with the compiled walker: the same
    leaves for every row, so the same probabilities bit for bit, whichever is used."""
    import copy

    import ospace_lib

    forest = ospace_lib.pretrained()._forest
    X = np.vstack([pair_features(f.xy, f.yaw)[0] for f in cocktail.frames[::20]])
    small = copy.copy(forest)
    small.SMALL_WALK = 10 ** 9                    # always numpy
    big = copy.copy(forest)
    big.SMALL_WALK = -1                           # always the walker (where scikit-learn has it)
    assert np.array_equal(small.leaves(X), big.leaves(X))
    assert np.array_equal(small.predict_proba1(X), big.predict_proba1(X))
    one = X[:15]                                  # one frame of six people takes the numpy walk
    assert len(one) * len(forest.roots) <= forest.SMALL_WALK
    assert np.array_equal(forest.leaves(one), big.leaves(one))


def test_groups_from_affinity_recovers_predict(load_named):
    """On SALSA (18 people, groups wider than the pair reach) and Coffee Break, cutting a
    detection's own probabilities gives its groups, at both T; a changed matrix changes them."""
    det = ospace_lib.pretrained()
    n = 0
    for name, step in (("SALSA", 6), ("CoffeeBreak/Seq2", 3)):
        for f in load_named(name).frames[::step]:
            for T in ("2/3", "1"):
                d = det.predict(f.xy, f.yaw, T=T)
                assert det.groups_from_affinity(d.extras["affinity"], T=T) == sorted(tuple(g) for g in d.groups)
                n += 1
    assert n > 100
    assert det.groups_from_affinity(np.zeros((0, 0))) == det.groups_from_affinity(np.eye(1)) == []
    A = np.full((3, 3), 0.9)
    assert det.groups_from_affinity(A) == [(0, 1, 2)]
    A[0, 1:] = A[1:, 0] = det.cut() - 0.01
    assert det.groups_from_affinity(A) == [(1, 2)]
    with pytest.raises(ValueError, match="square"):
        det.groups_from_affinity(np.ones((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        det.groups_from_affinity(np.full((2, 2), np.nan))


def test_the_cut_is_never_tuned_on_frames_without_annotations(cocktail):
    """Unannotated frames scored as "no groups" made a cut that finds nothing look perfect
    (F1 1.0), and the detector then found no group anywhere."""
    from ospace_lib.baselines.dante import DanteDetector
    from ospace_lib.train import fit

    train, val = cocktail.frames[:40], cocktail.frames[40:50]
    bare = [f.replace(groups=None) for f in val]
    det = AffinityDetector(max_iter=5, seed=0).fit(train, val)
    with pytest.raises(ValueError, match=rf"frame {bare[0].timestamp!r} has no annotated groups: the cut is tuned"):
        AffinityDetector(max_iter=5, seed=0).fit(train, bare)
    with pytest.raises(ValueError, match="has no annotated groups: the cut is tuned on labelled frames"):
        det.tune(bare)
    with pytest.raises(ValueError, match="has no annotated groups: the cut is tuned on labelled frames"):
        DanteDetector(max_epochs=1).tune(bare)
    with pytest.raises(ValueError, match="has no annotated groups: the validation frames choose the epoch"):
        fit(train, bare, cocktail.extent)
    with pytest.raises(ValueError, match="no validation frames: they choose the epoch"):
        fit(train, [], cocktail.extent)
    # a refit forgets the cuts it had: without validation frames they are 0.5 again, as documented
    det.thresholds_ = {"2/3": 0.2, "1": 0.8}
    assert det.fit(train).thresholds_ == {"2/3": 0.5, "1": 0.5}
    assert det.fit(train, None).thresholds_ == {"2/3": 0.5, "1": 0.5}


def test_bad_hyper_parameters_are_named():
    """Each refused in the constructor, by name, rather than deep inside scikit-learn at fit."""
    for kw, message in (({"seed": -1}, "seed must be a whole number from 0 to 4294967295, got -1"),   # sklearn's range
                        ({"seed": 2 ** 40}, "seed must be a whole number from 0 to 4294967295"),
                        ({"max_iter": "3"}, "max_iter must be a whole number, got '3'"),
                        ({"learning_rate": True}, "learning_rate must be a number, got True")):
        with pytest.raises(ValueError, match=message):
            AffinityDetector(**kw)
    assert AffinityDetector(seed=np.uint32(2 ** 32 - 1), max_iter=5.0).get_params()["seed"] == 2 ** 32 - 1
