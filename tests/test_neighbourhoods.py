"""Neighbourhoods: split a frame, and the detectors' groups do not change.

GCFF (each dataset's published setting; SALSA's tuned one) and the committed pair
detector at both T are run on the annotated frames of the four datasets with the split
and on the whole frame: the groups must be the same, frame by frame (the pair
detector's are held to the committed prediction files, written by the whole-frame
computation). Every frame of Cocktail Party and Coffee Break; SALSA's 1143 frames of 18
people are sampled here to keep the file under a minute (`benchmarks/same_groups.py`
checks every frame of every dataset).
"""

import numpy as np
import pytest

import ospace_lib
from ospace_lib.baselines import gcff as G
from ospace_lib.baselines.gcff import GCFF
from ospace_lib.beyond.affinity import (GCFF_GRID as G_GRID, PAIR_REACH, _pair_rows, _people_around, _Neighbours,
                                       _gcff_labels, pair_features)
from ospace_lib.neighbourhoods import (close_pairs, components, neighbourhoods, predict_by_neighbourhood,
                                       synthetic_crowd)
from ospace_lib.groups import labels_to_groups
from ospace_lib.predictions import groups_for_frames, read_predictions

DATASETS = ["CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"]
#: SALSA has no published GCFF setting: the one tuned on its training frames (reports/results.json)
SALSA_GCFF = (0.6, 1.0)


def _gcff_for(ds):
    return GCFF.for_dataset(ds) if ds.stride is not None else GCFF(*SALSA_GCFF)


@pytest.fixture(scope="module")
def affinity():
    return ospace_lib.pretrained("affinity")


@pytest.mark.parametrize("name", DATASETS)
def test_gcff_same_groups_split_or_not(name, load_named):
    ds = load_named(name)
    g = _gcff_for(ds)
    whole = GCFF(g.stride, g.mdl, split=False)
    assert g.split and not whole.split
    for f in ds.frames[:: 3 if name == "SALSA" else 1]:   # SALSA: every third frame, for time
        assert np.array_equal(g.partition(f.xy, f.yaw), whole.partition(f.xy, f.yaw)), f.timestamp


@pytest.mark.parametrize("name", DATASETS)
def test_pair_detector_same_groups_split_or_not(name, load_named, affinity):
    """Every annotated frame, both T: the split's groups are the committed prediction
    files' (written by the whole-frame computation), and, on a sample, the live
    whole-frame computation's."""
    ds = load_named(name)
    slug = name.replace("/", "-")
    cuts = [affinity.thresholds_["2/3"], affinity.thresholds_["1"]]
    refs = [groups_for_frames(read_predictions(f"reports/preds/beyond-affinity{sx}-seq80-{slug}.jsonl"), ds.frames)
            for sx in ("", "-T1")]
    whole = ospace_lib.pretrained("affinity")
    whole.split = False
    step = 12 if name == "SALSA" else 1     # SALSA (1143 frames of 18): every 12th here, for time
    for k, f in list(enumerate(ds.frames))[::step]:
        parts, _ = affinity._split_partition(f.xy, f.yaw, cuts)
        for part, ref in zip(parts, refs):
            assert sorted(labels_to_groups(f.ids, part)) == sorted(ref[k]), (name, f.timestamp)
    sample = ds.frames[:: 60 if name == "SALSA" else 16]        # the whole-frame run is the slow one
    for T in ("2/3", "1"):
        assert affinity.predict_frames(sample, T=T) == whole.predict_frames(sample, T=T), (name, T)


def test_gcff_costs_and_features_are_the_same_bits(load_named):
    """The split computes each cost and each pair feature with the whole frame's operations."""
    f = load_named("SALSA").frames[500]
    rng = np.random.default_rng(0)
    pos = f.xy * 100
    prop = pos + 60 * np.c_[np.cos(f.yaw), np.sin(f.yaw)]
    centres = prop + rng.normal(0, 40, prop.shape)
    P = len(pos)
    e_row, e_person = np.repeat(np.arange(P), P), np.tile(np.arange(P), P)
    flat = G._flat_costs(prop[None, :, 0], prop[None, :, 1], pos[:, 0], pos[:, 1], centres[:, 0], centres[:, 1],
                         e_row, e_person, np.zeros(P * P, int), np.full(P * P, 1e4), P)
    assert np.array_equal(flat.reshape(P, P).T, G._costs(prop, pos, centres, 1e4))
    X, i, j = pair_features(f.xy, f.yaw, split=False)
    hood = _Neighbours(f.xy, 2.0)        # a small reach: far pairs take the whole-row path
    sel = np.arange(0, len(i), 3)
    around = _people_around(_Neighbours(f.xy, PAIR_REACH).hood, i[sel], j[sel])
    rows = _pair_rows(f.xy, f.yaw, i[sel], j[sel], hood.ranks(i[sel], j[sel]), hood.ranks(j[sel], i[sel]),
                      hood.nearest_of(np.r_[i[sel], j[sel]]), around, _gcff_labels(f.xy, f.yaw, G_GRID, 10))
    assert np.array_equal(rows, X[sel])


def test_numpys_pairwise_sum_is_reproduced(rng):
    for n in (3, 7, 8, 9, 20, 127, 128, 129, 200, 300):
        a = np.where(rng.random((4, n)) < 0.4, 10 ** rng.uniform(0, 16, (4, n)), 0.0)
        r, p = np.nonzero(a)
        assert np.array_equal(G._pairwise_rows(r, p, a[r, p], 4, n), a.sum(axis=1)), n
    # a crowd's long rows, most of them empty, sparse in the rest (as occluders are)
    for n in (1000, 3001, 5000):
        a = np.where(rng.random((40, n)) < 0.01, 10 ** rng.uniform(0, 16, (40, n)), 0.0)
        a[rng.random(40) < 0.5] = 0.0
        r, p = np.nonzero(a)
        assert np.array_equal(G._pairwise_rows(r, p, a[r, p], 40, n), a.sum(axis=1)), n


def test_the_reach_bound(rng):
    # close_pairs: exactly the pairs closer than the reach, with the pair features' distances
    pts = rng.uniform(0, 20, (150, 2))
    i, j, d = close_pairs(pts, 3.0)
    D = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    a, b = np.nonzero(np.triu(D < 3.0, 1))
    assert np.array_equal(i, a) and np.array_equal(j, b) and np.array_equal(d, D[a, b])
    small = close_pairs(pts[:20], 3.0)                           # the brute-force path agrees
    keep = (i < 20) & (j < 20)
    assert np.array_equal(small[0], i[keep]) and np.array_equal(small[1], j[keep])
    # components: numbered by first member; the reach joins chains
    assert components(5, [3, 1], [4, 2]).tolist() == [0, 1, 1, 2, 2]
    assert neighbourhoods([[0, 0], [1, 0], [2, 0], [9, 0]], reach=1.5).tolist() == [0, 0, 0, 1]
    # GCFF's bound: a person can take a label only if its proposal is within
    # sqrt(mdl + held cost) of the label's centre; two pairs whose proposals are
    # farther apart than REACH_FACTOR * sqrt(mdl) are solved apart, and the result is
    # the whole frame's
    g = GCFF(stride=0.7, mdl=3.0)
    reach = G.REACH_FACTOR * np.sqrt(g.mdl)
    pair = np.array([[0.0, 0.0], [1.4, 0.0]])
    yaw = np.array([0.0, np.pi])
    for gap in (reach + 0.01, reach + 1.0, 0.5 * reach):
        xy = np.r_[pair, pair + [gap, 0.0]]
        hood = neighbourhoods(xy, np.r_[yaw, yaw], reach=reach, stride=g.stride)
        assert (hood.max() == 1) == (gap > reach)
        assert np.array_equal(g.partition(xy, np.r_[yaw, yaw]),
                              GCFF(0.7, 3.0, split=False).partition(xy, np.r_[yaw, yaw]))
    # the pair detector scores nothing beyond its reach unless GCFF joins the pair
    assert PAIR_REACH == 6.0


def test_the_certificate_merges_where_the_split_could_differ(monkeypatch):
    """With a reach far too small the first guess is wrong; the certificate must catch
    it, merge, and still give the whole frame's partition."""
    merges = []
    real = G._merge
    monkeypatch.setattr(G, "_merge", lambda *a: merges.append(1) or real(*a))
    settings = [(0.7, 3.0), (0.9, 6.0)]
    for seed in range(6):
        xy, yaw, _ = synthetic_crowd(40, spacing=2.0, seed=seed)
        got = G._split_segments(xy, yaw, settings, 10, reach_factor=0.3)
        for lab, (s, m) in zip(got, settings):
            assert np.array_equal(_renumber(lab), GCFF(s, m, split=False).partition(xy, yaw)), (seed, s, m)
    assert merges, "a reach of 0.3 sqrt(mdl) must need merging"


def _renumber(lab):
    first = {}
    return np.array([first.setdefault(v, len(first)) for v in lab.tolist()])


@pytest.mark.parametrize("n, edges", [(0, 0), (1, 0), (7, 3), (40, 600), (300, 2000), (300, 40)])
def test_both_ways_of_finding_components_agree(n, edges, monkeypatch):
    """The union-find (few edges) and scipy's sparse components (many) give the same labels,
    numbered by each component's first node, for random graphs with repeated and
    reversed edges and nodes alone."""
    from ospace_lib import neighbourhoods as N

    rng = np.random.default_rng(n + edges)
    i, j = rng.integers(0, max(n, 1), (2, edges)) if n else (np.zeros(0, int), np.zeros(0, int))
    i, j = np.r_[i, j[: edges // 4]], np.r_[j, i[: edges // 4]]
    monkeypatch.setattr(N, "_UNION_FIND_EDGES", 10**9)
    slow = components(n, i, j)
    monkeypatch.setattr(N, "_UNION_FIND_EDGES", -1)
    fast = components(n, i, j)
    assert fast.dtype == slow.dtype == np.int64 and fast.tolist() == slow.tolist()
    assert slow.tolist() == _renumber(slow).tolist()           # numbered by first appearance
    if n:
        assert (slow[i] == slow[j]).all()                      # every edge inside one component


def test_a_crowd_of_150_runs_and_splits(affinity):
    xy, yaw, truth = synthetic_crowd(150, spacing=3.0, seed=1)
    hood = neighbourhoods(xy, yaw, reach=G.REACH_FACTOR * np.sqrt(3.0), stride=0.7)
    assert hood.max() >= 10                         # many independent neighbourhoods
    d = affinity.predict(xy, yaw)
    assert d.labels.shape == (150,)
    # the obvious groups of the synthetic crowd are found, nearly all of them
    found = {tuple(g) for g in d.groups}
    assert sum(tuple(g) in found for g in truth) >= 0.8 * len(truth)
    gc = GCFF(0.7, 3.0).predict(xy, yaw)
    assert gc.labels.shape == (150,) and len(gc.groups) >= 0.6 * len(truth)


def test_a_neighbourhood_too_large_to_solve_is_refused_and_its_frame_named(affinity, monkeypatch):
    """A dense crowd is one neighbourhood, one problem whose memory grows as its size
    squared: past MAX_NEIGHBOURHOOD people it is refused, not run out of memory."""
    from ospace_lib import Frame

    xy, yaw, _ = synthetic_crowd(150, spacing=2.5, seed=0)
    lab = GCFF(0.7, 3.0).partition(xy, yaw)               # under the limit: solved
    biggest = max(np.bincount(neighbourhoods(xy, yaw, reach=G.REACH_FACTOR * np.sqrt(3.0), stride=0.7)))
    monkeypatch.setattr(G, "MAX_NEIGHBOURHOOD", biggest - 1)
    frame = Frame(timestamp=7, ids=np.arange(150), xy=xy, yaw=yaw)
    for det, lead in ((GCFF(0.7, 3.0), ""), (affinity, "the pair detector's GCFF features: ")):
        with pytest.raises(ValueError, match=rf"^the frame at timestamp 7: {lead}\d+ of the frame's 150 people stand "
                                             rf"in one neighbourhood .* at most {biggest - 1}: give the frame in parts"):
            det.predict_frames([frame])
    monkeypatch.setattr(G, "MAX_NEIGHBOURHOOD", biggest)
    assert np.array_equal(GCFF(0.7, 3.0).partition(xy, yaw), lab)


def test_predict_refuses_a_crowd_whose_affinity_would_not_fit(affinity, monkeypatch):
    """``predict`` returns a dense (P, P) affinity: past MAX_AFFINITY_PEOPLE it says so,
    and ``predict_frames``, which builds none, still gives the groups."""
    from ospace_lib import Frame
    from ospace_lib.beyond import affinity as A

    xy, yaw, _ = synthetic_crowd(150, spacing=3.0, seed=1)
    want = affinity.predict(xy, yaw).id_groups(np.arange(150))
    monkeypatch.setattr(A, "MAX_AFFINITY_PEOPLE", 149)
    with pytest.raises(ValueError, match=r"^150 people: predict's \(P, P\) affinity would take 0.0 GB \(it takes "
                                         r"at most 149 people\); predict_frames gives the groups without it"):
        affinity.predict(xy, yaw)
    assert affinity.predict_frames([Frame(timestamp=0, ids=np.arange(150), xy=xy, yaw=yaw)]) == [want]


def test_a_small_frame_is_scored_whole(affinity):
    """Up to SMALL_FRAME people every pair is scored, with the whole frame's numbers
    (here people far apart: the neighbourhood path would score none of the far pairs)."""
    from ospace_lib.beyond.affinity import SMALL_FRAME

    xy, yaw, _ = synthetic_crowd(SMALL_FRAME, spacing=8.0, seed=3)
    whole = ospace_lib.pretrained("affinity")
    whole.split = False
    d, w = affinity.predict(xy, yaw), whole.predict(xy, yaw)
    assert np.array_equal(d.extras["affinity"], w.extras["affinity"])
    assert d.groups == w.groups
    far = np.linalg.norm(xy[:, None] - xy[None], axis=2) > PAIR_REACH
    assert far.any() and (d.extras["affinity"][far] > 0).all()
    xy2, yaw2, _ = synthetic_crowd(SMALL_FRAME + 1, spacing=8.0, seed=3)   # one more: neighbourhoods
    far2 = np.linalg.norm(xy2[:, None] - xy2[None], axis=2) > PAIR_REACH
    assert far2.any() and (affinity.predict(xy2, yaw2).extras["affinity"][far2] == 0).any()


def test_predict_by_neighbourhood_lets_the_heatmap_detector_see_a_crowd():
    anyroom = ospace_lib.pretrained("anyroom")
    xy, yaw, truth = synthetic_crowd(60, spacing=6.0, seed=2)
    with pytest.raises(ValueError):
        anyroom.predict(xy, yaw)                      # 25 slots
    assert np.bincount(neighbourhoods(xy, reach=2.5)).max() <= 25
    d = predict_by_neighbourhood(anyroom, xy, yaw, reach=2.5)
    assert d.labels.shape == (60,) and d.centres.shape == (len(d.groups), 2)
    assert "neighbourhoods" in d.extras
    # GCFF through the same wrapper: its own answer (its split is exact anyway)
    g = GCFF(0.7, 3.0)
    xs, ys, _ = synthetic_crowd(30, spacing=4.0, seed=3)
    assert predict_by_neighbourhood(g, xs, ys, reach=8.0).groups == g.predict(xs, ys).groups
