"""GCFF baseline: published scores on real data, hand-made scenes, input checks."""

import functools
import warnings

import numpy as np
import pytest

from ospace_lib.baselines import gcff as G
from ospace_lib.baselines.gcff import GCFF, MAX_EXACT_LABELS, _costs, _solve_exact, _solve_expansion, labels_to_groups
from ospace_lib.datasets import Frame
from ospace_lib.metrics import score_both
from ospace_lib.reference import PUBLISHED_GCFF

from conftest import _load_or_skip

# Setti et al. 2015, original code, settings_gc.mat, all annotated frames:
# (T=2/3 P, R, F1), (T=1 P, R, F1)
PUBLISHED = {name: (v["T=2/3"], v["T=1"]) for name, v in PUBLISHED_GCFF.items()}
# Cocktail Party: last 32 annotated frames, and 5 sequential folds of 64 frames (F1 T=2/3, T=1)
TEST_PART = (0.968, 0.781)
FOLDS = [(0.759, 0.496), (0.910, 0.687), (0.807, 0.565), (0.827, 0.674), (0.938, 0.777)]
TOL = 0.01


@functools.lru_cache(maxsize=None)
def _dataset(name):
    return _load_or_skip(name)


@functools.lru_cache(maxsize=None)
def _predictions(name):
    d = _dataset(name)
    return GCFF.for_dataset(d).predict_frames(d)


def _scores(name, sl=slice(None)):
    d = _dataset(name)
    det = _predictions(name)[sl]
    sc = score_both([f.groups for f in d.frames[sl]], det)
    return sc["T=2/3"], sc["T=1"]


# --------------------------------------------------------------------------------------
# published numbers


@pytest.mark.parametrize("name", list(PUBLISHED))
def test_published_scores(name):
    got = _scores(name)
    for score, want in zip(got, PUBLISHED[name]):
        assert (score.precision, score.recall, score.f1) == pytest.approx(want, abs=TOL), (name, got)


def test_cocktail_party_test_part():
    card, full = _scores("CocktailParty", slice(288, 320))
    assert (card.f1, full.f1) == pytest.approx(TEST_PART, abs=TOL)


@pytest.mark.parametrize("k", range(5))
def test_cocktail_party_folds(k):
    card, full = _scores("CocktailParty", slice(64 * k, 64 * (k + 1)))
    assert (card.f1, full.f1) == pytest.approx(FOLDS[k], abs=TOL)


def test_for_dataset_uses_published_parameters():
    d = _dataset("CocktailParty")
    m = GCFF.for_dataset(d)
    assert (m.stride, m.mdl, m.max_iter) == (pytest.approx(0.7), pytest.approx(3.0), 10)


def test_for_dataset_without_parameters_names_it():
    class NoParams:
        name = "SALSA"
        stride = None
        mdl = None

    with pytest.raises(ValueError, match="SALSA"):
        GCFF.for_dataset(NoParams())


def test_predictions_match_the_committed_prediction_files():
    # the report's GCFF groups, frame by frame (a change to GCFF shows up here, not only in F1)
    from pathlib import Path

    from ospace_lib.predictions import groups_for_frames, read_predictions

    preds = Path(__file__).resolve().parents[1] / "reports" / "preds"
    for name in ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2"):
        d = _dataset(name)
        committed = groups_for_frames(read_predictions(preds / f"gcff-{name.replace('/', '-')}.jsonl"), d.frames)
        assert [sorted(map(tuple, g)) for g in committed] == [sorted(g) for g in _predictions(name)], name


# --------------------------------------------------------------------------------------
# hand-made scenes (Cocktail Party parameters: stride 0.7 m, mdl 3 m²)

MODEL = GCFF(stride=0.7, mdl=3.0)


def test_two_facing_pairs_far_apart():
    xy = [[0.0, 0.0], [1.4, 0.0], [10.0, 5.0], [10.0, 6.4]]
    yaw = [0.0, np.pi, np.pi / 2, -np.pi / 2]
    labels = MODEL.partition(xy, yaw)
    assert labels.tolist() == [0, 0, 1, 1]
    frame = Frame(timestamp=0, ids=[11, 12, 21, 22], xy=xy, yaw=yaw)
    assert MODEL.predict_frames([frame]) == [[(11, 12), (21, 22)]]
    d = MODEL.predict(xy, yaw)
    assert d.groups == [[0, 1], [2, 3]] and d.labels.tolist() == [0, 0, 1, 1]
    # each centre: the mean of its members' proposals, 0.7 m in front of them
    assert np.allclose(d.centres, [[0.7, 0.0], [10.0, 5.7]])


def test_person_facing_away_is_alone():
    xy = [[0.0, 0.0], [1.4, 0.0], [0.7, -1.2]]
    yaw = [0.0, np.pi, -np.pi / 2]  # the third stands by the pair but looks away
    labels = MODEL.partition(xy, yaw)
    assert labels[0] == labels[1] != labels[2]
    # facing the pair instead, the same person joins
    labels = MODEL.partition(xy, [0.0, np.pi, np.pi / 2])
    assert len(set(labels.tolist())) == 1


def test_person_hidden_behind_another_is_excluded():
    pair_xy, pair_yaw = [[-0.7, 0.0], [0.7, 0.0]], [0.0, np.pi]  # o-space centre at the origin
    # C faces the centre from 2 m, its proposal 1.3 m away (1.69 m² < mdl): it would join,
    # but it stands right behind A, so the visibility penalty keeps it out
    behind = MODEL.partition(pair_xy + [[-2.0, 0.0]], pair_yaw + [0.0])
    assert behind[0] == behind[1] != behind[2]
    # the same person at the same distance, with a clear view of the centre, joins
    side = MODEL.partition(pair_xy + [[0.0, -2.0]], pair_yaw + [np.pi / 2])
    assert len(set(side.tolist())) == 1
    # the penalty itself: 100 ** (cos * |d_C| / |d_A|) cm², here cos = 1, ratio 200/70
    pos = np.array(pair_xy + [[-2.0, 0.0]]) * 100
    prop = pos + 70 * np.array([[1, 0], [-1, 0], [1, 0]])
    cost = _costs(prop, pos, np.zeros((1, 2)), 30000.0)
    assert cost[:, 0] == pytest.approx([0.0, 0.0, 130.0**2 + 100 ** (200 / 70)])


def test_results_do_not_depend_on_the_origin():
    rng = np.random.default_rng(1)
    xy, yaw = rng.uniform(0, 5, (8, 2)), rng.uniform(-np.pi, np.pi, 8)
    a = MODEL.partition(xy, yaw)
    b = MODEL.partition(xy + [100.0, -40.0], yaw)
    assert a.tolist() == b.tolist()


def test_empty_and_single_person():
    assert MODEL.partition(np.zeros((0, 2)), np.zeros(0)).shape == (0,)
    assert MODEL.partition([], []).shape == (0,)
    assert MODEL.predict_frames([Frame(timestamp=0, ids=[], xy=np.zeros((0, 2)), yaw=[])]) == [[]]
    assert MODEL.partition([[1.0, 2.0]], [0.3]).tolist() == [0]
    assert MODEL.predict_frames([Frame(timestamp=0, ids=[5], xy=[[1.0, 2.0]], yaw=[0.3])]) == [[]]


def test_labels_are_numbered_by_first_appearance():
    xy = [[10.0, 5.0], [0.0, 0.0], [10.0, 6.4], [1.4, 0.0], [30.0, 30.0]]
    yaw = [np.pi / 2, 0.0, -np.pi / 2, np.pi, 0.0]
    assert MODEL.partition(xy, yaw).tolist() == [0, 1, 0, 1, 2]


def test_labels_to_groups():
    assert labels_to_groups([7, 3, 5, 9], [1, 0, 1, 2]) == [(5, 7)]
    assert labels_to_groups([7, 3, 5, 9], [1, 0, 1, 2], min_size=1) == [(3,), (5, 7), (9,)]
    assert labels_to_groups([], []) == []
    with pytest.raises(ValueError):
        labels_to_groups([1, 2], [0])
    with pytest.raises(ValueError):
        labels_to_groups([1, 1], [0, 0])
    with pytest.raises(ValueError):
        labels_to_groups([1, 2], [0, 0], min_size=0)


# --------------------------------------------------------------------------------------
# solvers


def _energy(cost, lab, h):
    return cost[np.arange(len(lab)), lab].sum() + h * len(np.unique(lab))


def test_exact_solver_is_never_worse_than_expansion():
    rng = np.random.default_rng(0)
    for _ in range(50):
        P = int(rng.integers(2, 10))
        cost = rng.uniform(0, 4, (P, P)) ** 3
        h = float(rng.uniform(1, 20))
        ex = _solve_exact(cost, h)
        al = _solve_expansion(cost, h, np.arange(P))
        assert _energy(cost, ex, h) <= _energy(cost, al, h) + 1e-9
        # brute force on the smallest problems
        if P <= 5:
            import itertools

            best = min(_energy(cost, np.array(l), h) for l in itertools.product(range(P), repeat=P))
            assert _energy(cost, ex, h) == pytest.approx(best)


def test_expansion_result_is_a_local_minimum():
    rng = np.random.default_rng(2)
    cost = rng.uniform(0, 3, (12, 12)) ** 3
    h = 8.0
    lab = _solve_expansion(cost, h, np.arange(12))
    e = _energy(cost, lab, h)
    for i in range(12):  # no single person can move to a better label
        for l in range(12):
            moved = lab.copy()
            moved[i] = l
            assert _energy(cost, moved, h) >= e - 1e-9


def test_expansion_by_candidates_is_the_full_scan(monkeypatch):
    """Large problems look for a move's people among each label's candidates (costs below
    h plus a bound on the current costs, found again when a cost passes the bound): the
    same labels and held costs as scanning everyone, on problems that start from one
    label a person (the first solve) and from a coarser labelling (later solves)."""
    built = []
    real = G._candidates
    monkeypatch.setattr(G, "_candidates", lambda block, limit: built.append(limit) or real(block, limit))
    rng = np.random.default_rng(5)
    rebuilt = 0
    for trial in range(80):
        # a tight bound in some trials, so that it is passed and the candidates found again
        monkeypatch.setattr(G, "_CANDIDATE_SLACK", 1.0 if trial < 40 else 0.0)
        n = int(rng.integers(2, 40))
        L = n if trial % 2 == 0 else int(rng.integers(1, n + 1))
        pts = rng.uniform(0, 6, (n, 2))
        cen = pts[rng.integers(0, n, L)] + rng.normal(0, 0.3, (L, 2))
        block = ((pts[None] - cen[:, None]) ** 2).sum(-1) * 1e4 + rng.exponential(1e3, (L, n)) * (rng.random((L, n)) < 0.1)
        h = float(rng.uniform(0.5, 6)) * 1e4
        init = np.arange(n) if L == n else block.argmin(axis=0)  # later solves: near their centres
        built.clear()
        want = G._expand(block.tolist(), h, init.tolist())
        got = G._expand(block.tolist(), h, init.tolist(), block)
        assert got == want, trial
        rebuilt += len(built) > 1
    assert rebuilt >= 5  # the bound was passed and the candidates found again


def test_small_frames_solve_every_setting_at_once_with_the_same_labels():
    """Up to _SMALL_FRAME people, every setting is solved in one dense pass: the same
    labels, number for number, as each setting's whole-frame loop, crowded frames (where
    people hide one another) included."""
    from ospace_lib.neighbourhoods import synthetic_crowd

    grid = [(0.5, 1.0), (0.7, 3.0), (0.9, 1.0), (0.2, 0.7), (0.6, 8.0)]
    hidden = 0
    for s in range(60):
        P = 2 + s % (G._SMALL_FRAME - 1)
        xy, yaw, _ = synthetic_crowd(P, spacing=1.0 + (s % 4) * 0.75, seed=s)
        got = G._split_segments(xy, yaw, grid, 10)
        for (stride, mdl), lab in zip(grid, got):
            assert np.array_equal(lab, GCFF(stride, mdl, split=False)._segment(xy, yaw)), (s, stride, mdl)
        pos = xy * 100
        prop = pos + 70 * np.c_[np.cos(yaw), np.sin(yaw)]
        hidden += bool((_costs(prop, pos, prop, 3e4) > ((prop[:, None] - prop[None]) ** 2).sum(-1)).any())
    assert hidden >= 10  # the visibility penalty is exercised


def test_exact_solver_option_and_its_limit():
    m = GCFF(0.7, 3.0, solver="exact")
    xy = [[0.0, 0.0], [1.4, 0.0], [10.0, 5.0], [10.0, 6.4]]
    assert m.partition(xy, [0.0, np.pi, np.pi / 2, -np.pi / 2]).tolist() == [0, 0, 1, 1]
    n = MAX_EXACT_LABELS + 1
    with pytest.raises(ValueError, match="exact"):
        m.partition(np.zeros((n, 2)) + np.arange(n)[:, None], np.zeros(n))


def test_many_people_with_expansion():
    rng = np.random.default_rng(3)
    xy, yaw = rng.uniform(0, 8, (25, 2)), rng.uniform(-np.pi, np.pi, 25)
    labels = MODEL.partition(xy, yaw)
    assert labels.shape == (25,) and set(labels.tolist()) == set(range(labels.max() + 1))


# --------------------------------------------------------------------------------------
# input checks


@pytest.mark.parametrize(
    "xy, yaw",
    [
        ([[0.0, 0.0, 0.0]], [0.0]),  # xy not (P, 2)
        ([0.0, 0.0], [0.0]),  # 1-D xy
        ([[0.0, 0.0], [1.0, 1.0]], [0.0]),  # yaw too short
        ([[0.0, 0.0]], [[0.0]]),  # yaw not 1-D
        ([[np.nan, 0.0]], [0.0]),
        ([[0.0, np.inf]], [0.0]),
        ([[0.0, 0.0]], [np.nan]),
        ([["a", "b"]], [0.0]),
    ],
)
def test_invalid_frames(xy, yaw):
    with pytest.raises(ValueError):
        MODEL.partition(xy, yaw)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(stride=-0.1, mdl=3.0),
        dict(stride=np.nan, mdl=3.0),
        dict(stride=0.7, mdl=0.0),
        dict(stride=0.7, mdl=-1.0),
        dict(stride=0.7, mdl=np.inf),
        dict(stride="0.7", mdl=3.0),
        dict(stride=0.7, mdl=3.0, max_iter=0),
        dict(stride=0.7, mdl=3.0, max_iter=2.5),
        dict(stride=0.7, mdl=3.0, solver="greedy"),
    ],
)
def test_invalid_parameters(kwargs):
    with pytest.raises(ValueError):
        GCFF(**kwargs)


def test_predict_frames_needs_frames():
    with pytest.raises(ValueError, match=r"frames\[0\] must have ids, xy and yaw"):
        MODEL.predict_frames(np.zeros((2, 2)))


def test_old_names_warn_and_still_answer():
    xy, yaw = [[0.0, 0.0], [1.4, 0.0]], [0.0, np.pi]
    f = Frame(timestamp=0, ids=[4, 9], xy=xy, yaw=yaw)
    with pytest.warns(DeprecationWarning, match="partition"):
        assert MODEL.predict_frame(xy, yaw).tolist() == [0, 0]
    with pytest.warns(DeprecationWarning, match="predict_frames"):
        assert MODEL.predict_groups(f) == [(4, 9)]
    with pytest.warns(DeprecationWarning, match="predict_frames"):
        assert MODEL.predict([f]) == [[(4, 9)]]
    # the old one-argument form takes frames only: missing orientations fail as in the other detectors
    for xy_only in (None, xy, np.zeros((2, 2))):
        with pytest.raises(ValueError, match=r"(orientations|positions) missing \(None\)"):
            MODEL.predict(xy_only, None)


def test_a_setting_in_centimetres_is_named():
    from ospace_lib.validation import UnitsWarning

    with pytest.warns(UnitsWarning, match=r"GCFF\(stride=70, mdl=30000\) looks like centimetres"):
        GCFF(stride=70, mdl=30000)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        GCFF(stride=0.7, mdl=3.0)
