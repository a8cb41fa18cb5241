"""The C inner loops (``ospace_lib._speedups``) give the Python code's numbers, bit for bit:
GCFF's alpha-expansion (labels and held costs) and the walk down the boosted trees
(leaves), on random problems built to hit ties and thresholds, and the pair detector's
groups and affinities on real frames.

Where a C compiler and Python's headers are on the machine the module must have been built
(a failure, not a skip: CI must not silently run the slow path); elsewhere these tests are
skipped."""

import os
import shutil
import sysconfig
from pathlib import Path

import numpy as np
import pytest

import ospace_lib
import ospace_lib.baselines.gcff as G
import ospace_lib.beyond.affinity as A
from ospace_lib import _compiled

if os.environ.get("OSPACE_PURE_PYTHON", "") not in ("", "0"):
    pytest.skip("the C loops are turned off (OSPACE_PURE_PYTHON)", allow_module_level=True)
if not _compiled.available():
    if (shutil.which("cc") or shutil.which("gcc")) and Path(sysconfig.get_paths()["include"], "Python.h").is_file():
        pytest.fail("ospace_lib._speedups is not built although a C compiler and Python's headers are here: "
                    "reinstall with `pip install --no-build-isolation -e .`", pytrace=False)
    pytest.skip("ospace_lib._speedups is not built (no C compiler or no Python headers)", allow_module_level=True)

C = _compiled.speedups


def _c_expand(block, h, init):
    lab = np.empty(block.shape[1], dtype=np.int64)
    held = np.empty(block.shape[1])
    C.expand(np.ascontiguousarray(block), h, np.asarray(init, dtype=np.int64), lab, held, G._MAX_CYCLES)
    return lab.tolist(), held.tolist()


def _problems(rng, count):
    """Random expansion problems like GCFF's (points near centres, in cm², some hidden
    people's penalties), a third of them on a coarse integer grid so that deltas tie."""
    for trial in range(count):
        n = int(rng.integers(1, 45))
        L = n if trial % 2 == 0 else int(rng.integers(1, n + 1))
        scale = 1e4 if trial % 3 else 1.0
        pts = rng.uniform(0, 6, (n, 2))
        cen = pts[rng.integers(0, n, L)] + rng.normal(0, 0.3, (L, 2))
        block = ((pts[None] - cen[:, None]) ** 2).sum(-1) * scale
        block += rng.exponential(1e3, (L, n)) * (rng.random((L, n)) < 0.1)
        h = float(rng.uniform(0.5, 6)) * scale
        if trial % 3 == 0:  # ties: small integers, h among them
            block = np.round(block / scale * 4)
            h = float(np.round(h / scale * 4))
        if trial % 5 == 0:  # more ties: costs of 0 to 3 and h of 1 or 2, starting coarse
            block = rng.integers(0, 4, (L, n)).astype(float)
            h = float(rng.integers(1, 3))
            init = rng.integers(0, L, n)
            yield trial, block, h, init
            continue
        init = np.arange(n) if L == n else block.argmin(axis=0)
        yield trial, block, h, init


def test_expansion_in_c_is_the_python_expansion():
    rng = np.random.default_rng(11)
    moved = 0
    for trial, block, h, init in _problems(rng, 600):
        want = G._expand(block.tolist(), h, init.tolist())
        got = _c_expand(block, h, init)
        assert got[0] == want[0], trial
        assert got[1] == list(want[1]), trial  # the held costs, exactly
        moved += got[0] != init.tolist()
    assert moved > 300  # most problems change their labels: the moves are exercised


def test_expansion_in_c_refuses_inconsistent_arrays():
    cost = np.zeros((3, 4))
    with pytest.raises(ValueError, match="init in range"):
        C.expand(cost, 1.0, np.array([0, 1, 2, 3]), np.empty(4, dtype=np.int64), np.empty(4), 10)
    with pytest.raises(ValueError):
        C.expand(np.zeros(10), 1.0, np.zeros(4, dtype=np.int64), np.empty(4, dtype=np.int64), np.empty(4), 10)
    with pytest.raises(TypeError, match="float64"):
        C.expand(cost.astype(np.float32), 1.0, np.zeros(4, dtype=np.int64), np.empty(4, dtype=np.int64),
                 np.empty(4), 10)


def test_batched_expansion_is_each_problem_solved_and_renumbered():
    """expand_batch: each problem's expansion from its labels, renumbered 0..k-1 in order
    of the old label numbers, its held costs the larger of before and during."""
    rng = np.random.default_rng(4)
    probs = [p for _, *p in _problems(rng, 60)]
    cost = np.concatenate([b.reshape(-1) for b, _, _ in probs])
    Ls = np.array([b.shape[0] for b, _, _ in probs])
    ns = np.array([b.shape[1] for b, _, _ in probs])
    c_off, m_off = np.cumsum(Ls * ns) - Ls * ns, np.cumsum(ns) - ns
    seg = np.concatenate([i for _, _, i in probs]).astype(np.int64)
    held = rng.uniform(0, 2e4, len(seg))
    before = held.copy()
    ks, changed = np.empty(len(probs), dtype=np.int64), np.empty(len(probs), dtype=np.int64)
    C.expand_batch(cost, c_off, Ls, ns, np.array([h for _, h, _ in probs]), m_off, seg, held, ks, changed,
                   G._MAX_CYCLES)
    for k, (block, h, init) in enumerate(probs):
        lab, hd = G._expand(block.tolist(), h, init.tolist())
        rank = {u: r for r, u in enumerate(sorted(set(lab)))}
        sl = slice(m_off[k], m_off[k] + ns[k])
        assert seg[sl].tolist() == [rank[u] for u in lab], k
        assert np.array_equal(held[sl], np.maximum(before[sl], hd)), k
        assert ks[k] == len(rank) and changed[k] == (seg[sl].tolist() != init.tolist()), k
    with pytest.raises(ValueError, match="inconsistent"):
        C.expand_batch(cost, c_off, Ls, ns + 1, np.ones(len(probs)), m_off, seg, held, ks, changed, 10)


def test_tree_walk_in_c_reaches_the_numpy_leaves():
    det = ospace_lib.pretrained()
    forest = det._forest
    rng = np.random.default_rng(3)
    F = int(forest.feature.max()) + 1
    X = rng.normal(0, 2, (3000, F))
    # a third of the entries exactly on a threshold the trees use for that feature
    split = forest.left != np.arange(len(forest.left))
    feats, thrs = forest.feature[split], forest.threshold[split]
    on = rng.random(X.shape) < 0.33
    for r, c in zip(*np.nonzero(on)):
        mine = thrs[feats == c]
        if len(mine):
            X[r, c] = mine[rng.integers(len(mine))]
    got = forest.leaves(X)
    speed, A.speedups = A.speedups, None
    try:
        forest.SMALL_WALK = 10 ** 12  # the numpy level walk, whatever the size
        want = forest.leaves(X)
        del forest.SMALL_WALK
        compiled = forest.leaves(X)  # scikit-learn's walker, where it is there
    finally:
        A.speedups = speed
    assert np.array_equal(got, want)
    assert np.array_equal(got, compiled)
    assert len(np.unique(got)) > 500  # many leaves reached


def test_pair_detector_in_c_and_in_python_agree_on_real_frames(cocktail, load_named, monkeypatch):
    """Every group and every affinity bit, on Cocktail Party and SALSA frames (SALSA's
    18 people take the neighbourhood split, Cocktail Party's 6 the small-frame path), and
    GCFF's labels, in C and with the C module switched off."""
    from ospace_lib.neighbourhoods import synthetic_crowd

    det = ospace_lib.pretrained()
    salsa = load_named("SALSA")
    frames = list(cocktail)[::8] + list(salsa)[::40]
    scenes = [(f.xy, f.yaw) for f in frames] + [synthetic_crowd(n, spacing=2.5, seed=n)[:2] for n in (30, 60)]

    def run():
        out = []
        for xy, yaw in scenes:
            d = det.predict(xy, yaw)
            out.append((d.groups, d.extras["affinity"].copy(), G.GCFF(0.7, 3.0).predict(xy, yaw).groups))
        return out

    fast = run()
    monkeypatch.setattr(G, "speedups", None)
    monkeypatch.setattr(A, "speedups", None)
    slow = run()
    assert len(fast) > 40
    for k, ((g1, a1, c1), (g2, a2, c2)) in enumerate(zip(fast, slow)):
        assert g1 == g2 and c1 == c2, k
        assert np.array_equal(a1, a2), k
