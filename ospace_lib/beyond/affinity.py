"""Groups from learned pairwise affinities: who stands in the same o-space as whom.

The paper's detector finds o-space centres first and assigns people to them afterwards;
on Cocktail Party the assignment, not the heatmap, limits exact-group (T=1) F1. This
module learns the assignment directly, as DANTE does: a classifier scores every pair of
people in a frame ("same group?"), and groups are the clusters of high affinity
(average linkage, cut at a threshold tuned on validation frames for each T).

A pair is described by quantities that do not change when the floor is moved or
rotated: distance, where each person looks relative to the other, the distance of their
o-space proposals at several strides, neighbour ranks, how many people stand in the
pair's neighbourhood, and whether GCFF (:mod:`ospace_lib.baselines.gcff`) puts the two
together for a grid of its parameters (the graph cut sees the whole neighbourhood, so
this is each pair's context). So one model serves rooms of any size without a canvas or
grid, and people out of reach of a pair change nothing about it: a robot may pass
everyone its tracker sees, however far.

The classifier is scikit-learn's gradient-boosted trees
(:class:`~sklearn.ensemble.HistGradientBoostingClassifier`), seeded.
"""

from __future__ import annotations

import functools
import sys
import warnings
from pathlib import Path
from typing import Sequence

import numpy as np

from .._compiled import speedups
from ..baselines.gcff import FRAME_REACH, GCFF, _split_segments
from ..checkpoint import CheckpointError, build_detector, check_thresholds, register_kind, require, write_checkpoint
from ..detection import T_KEYS, Detection, Detector, as_frames, proposal_centres, same_exactly
from ..validation import check_annotated, check_number, check_positions, check_whole, frame_positions
from ..groups import labels_to_groups
from ..metrics import score_both
from ..neighbourhoods import close_pairs, components, neighbourhoods, triu_pairs
from .linkage import average_link

__all__ = ["pair_features", "pair_targets", "average_link", "AffinityDetector", "FeatureCache", "FEATURES",
           "GCFF_GRID", "CHECKPOINT_KIND", "MAX_AFFINITY_PEOPLE"]

#: GCFF parameters (stride m, mdl m²) whose co-membership is a pair feature. Label costs
#: of 6 m² as well (nine settings) score the same when the model is chosen (the left-out
#: datasets, Cocktail Party's fold validation blocks, the validation parts) but cost a third
#: of the time in a crowd, where they join everyone into one large neighbourhood
#: (``benchmarks/gcff_grid_variants.py``).
GCFF_GRID = tuple((s, m) for s in (0.5, 0.7, 0.9) for m in (1.0, 3.0))
#: Metres: the pair detector scores only pairs closer than this, and the pairs that
#: some GCFF setting of :data:`GCFF_GRID` puts in one group; every other pair is taken
#: to be below the cut (see :meth:`AffinityDetector.predict`; on every frame of the four
#: datasets, no pair this far apart scores above 0.002).
PAIR_REACH = 6.0
#: Frames of up to this many people are scored whole (every pair, one average linkage):
#: the whole frame's computation itself, and cheaper there than finding neighbourhoods.
SMALL_FRAME = 12
#: The most people ``predict`` takes: its ``extras["affinity"]`` is a dense (P, P) matrix,
#: 3.2 GB at 20,000 people (the largest crowd benchmarked). ``predict_frames`` builds
#: no such matrix and takes any crowd whose neighbourhoods GCFF can solve.
MAX_AFFINITY_PEOPLE = 20_000
#: Strides (m) at which the distance of two people's o-space proposals is a feature.
PROPOSAL_STRIDES = (0.5, 0.7, 0.9)
#: ``n_people`` is the number of people in the pair's neighbourhood (people joined through
#: anyone closer than :data:`PAIR_REACH`; for two people in different neighbourhoods, the
#: people of both): on every frame of the four datasets and the synthetic scenes that is
#: the whole frame, but people out of reach, a robot's view of a whole hall, do not count.
FEATURES = (("distance", "facing_sum", "facing_product", "side_sum", "relative_orientation",
             "facing_min", "facing_max")
            + tuple(f"proposal_gap_{s}" for s in PROPOSAL_STRIDES)
            + ("rank_min", "rank_max", "n_people", "distance_over_nearest")
            + tuple(f"gcff_{s}_{m}" for s, m in GCFF_GRID))
#: The ``kind`` in an affinity checkpoint's manifest.
CHECKPOINT_KIND = "ospace-affinity"
THRESHOLDS = tuple(np.round(np.arange(0.1, 0.91, 0.05), 2))


@functools.lru_cache(maxsize=16)
def _gcff_models(grid: tuple, max_iter: int) -> tuple:
    """GCFF detectors for a grid of settings (immutable, so built once)."""
    return tuple(GCFF(stride=s, mdl=m, max_iter=max_iter) for s, m in grid)


def pair_features(xy, yaw, gcff_grid=GCFF_GRID, gcff_iter: int = 10, *,
                  validate: bool = True, split: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features of every pair of people in one frame.

    Parameters
    ----------
    xy : array (P, 2)
        Positions in metres.
    yaw : array (P,)
        Orientations in radians.
    gcff_grid : sequence of (stride, mdl)
        GCFF settings whose co-membership indicators are appended (see :data:`FEATURES`).
    gcff_iter : int, default 10
        GCFF's ``max_iter`` for them (assignment solves, each followed by moving the centres).
    validate : bool, default True
        Check shapes and finiteness first (:func:`~ospace_lib.datasets.check_positions`);
        ``False`` only for arrays that check already returned.
    split : bool, default True
        Run GCFF neighbourhood by neighbourhood (the same partitions, faster);
        ``False``: on the whole frame, as before the split (the reference the tests hold
        the split to).

    Returns
    -------
    X : ndarray (P*(P-1)/2, F)
    i, j : ndarray of int
        The pair of each row (``i < j``).
    """
    if validate:
        xy, yaw = check_positions(xy, yaw)
    P = len(xy)
    if P < 2:
        e = np.zeros(0, dtype=np.int64)
        return np.zeros((0, len(FEATURES) - len(GCFF_GRID) + len(gcff_grid))), e, e
    if split:
        labels = _gcff_labels(xy, yaw, tuple(gcff_grid), gcff_iter)
    else:
        labels = [GCFF(stride=st, mdl=m, max_iter=gcff_iter, split=False).partition(xy, yaw, validate=False)
                  for st, m in gcff_grid]
    return _frame_rows(xy, yaw, labels)


def _frame_rows(xy, yaw, labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`pair_features` of every pair of a frame of two or more people, given the
    GCFF labels of each setting: the frame-level quantities from the whole (P, P)
    matrix of distances."""
    P = len(xy)
    i, j = np.triu_indices(P, 1)
    D = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    np.fill_diagonal(D, np.inf)
    rank = np.argsort(np.argsort(D, axis=1, kind="stable"), axis=1, kind="stable")
    nearest = D.min(axis=1)
    hood = neighbourhoods(xy, reach=PAIR_REACH)
    return _pair_rows(xy, yaw, i, j, rank[i, j], rank[j, i], nearest, _people_around(hood, i, j), labels), i, j


def _people_around(hood, i, j) -> np.ndarray:
    """The ``n_people`` feature of the pairs ``(i, j)`` (see :data:`FEATURES`), given each
    person's neighbourhood label ``hood``."""
    size = np.bincount(hood)
    a, b = hood[i], hood[j]
    return np.where(a == b, size[a], size[a] + size[b]).astype(float)


def _gcff_labels(xy, yaw, grid: tuple, gcff_iter: int, hood=None) -> list:
    """GCFF's partition of the frame for each setting of ``grid`` (all settings solved
    together, neighbourhood by neighbourhood: :func:`~ospace_lib.baselines.gcff._split_segments`,
    the partitions of :meth:`GCFF.partition <ospace_lib.baselines.gcff.GCFF.partition>`).
    ``hood``: the frame's neighbourhoods at :data:`PAIR_REACH`, when known (GCFF splits at
    the same reach, so they are its own)."""
    if len(xy) < 2 or not grid:
        return [np.zeros(len(xy), dtype=np.int64) for _ in grid]
    if PAIR_REACH != FRAME_REACH:
        hood = None
    try:
        return _split_segments(xy, yaw, grid, gcff_iter, hood=hood)
    except ValueError as e:     # a crowd too dense for one of the settings the features hold
        raise ValueError(f"the pair detector's GCFF features: {e}") from None


def _pair_rows(xy, yaw, i, j, rank_ij, rank_ji, nearest, people, labels) -> np.ndarray:
    """The feature rows (:data:`FEATURES`) of the pairs ``(i[k], j[k])`` of one frame,
    given the frame's neighbour ranks of the pairs (``rank_ij``: j's rank among i's
    neighbours by distance), each person's nearest-neighbour distance, the people around
    each pair (:func:`_people_around`) and the GCFF labels of each setting. Every number is an elementwise function of those, so a
    pair's row is the same bits whichever other pairs are computed with it."""
    d = xy[j] - xy[i]
    dist = np.linalg.norm(d, axis=1) + 1e-9
    bearing = np.arctan2(d[:, 1], d[:, 0])
    ci = np.cos(bearing - yaw[i])            # 1: i looks straight at j
    cj = np.cos(bearing + np.pi - yaw[j])    # 1: j looks straight at i
    si = np.abs(np.sin(bearing - yaw[i]))
    sj = np.abs(np.sin(bearing + np.pi - yaw[j]))
    f = [dist, ci + cj, ci * cj, si + sj, np.cos(yaw[j] - yaw[i]), np.minimum(ci, cj), np.maximum(ci, cj)]
    heading = np.c_[np.cos(yaw), np.sin(yaw)]
    for s in PROPOSAL_STRIDES:
        f.append(np.linalg.norm((xy[i] + s * heading[i]) - (xy[j] + s * heading[j]), axis=1))
    f += [np.minimum(rank_ij, rank_ji), np.maximum(rank_ij, rank_ji), people,
          dist / (np.minimum(nearest[i], nearest[j]) + 1e-6)]
    for lab in labels:
        f.append((lab[i] == lab[j]).astype(float))
    return np.stack(f, axis=1).astype(float)


class _Neighbours:
    """A frame's pairs closer than ``reach`` metres, and the frame-level quantities of
    any pair (neighbour ranks, nearest neighbours) computed without the (P, P) matrix.

    The rank of j among i's neighbours is the number of people nearer to i than j
    (ties: of lower index), so for a pair closer than ``reach`` it is found among i's
    neighbours within ``reach``; for a pair farther apart, i's whole row of distances
    is computed, as :func:`pair_features` computes it. Both give its bits exactly."""

    def __init__(self, xy, reach):
        self.xy = xy
        self.P = len(xy)
        self.reach = reach
        self.i, self.j, self.dist = close_pairs(xy, reach)
        src = np.r_[self.i, self.j]
        dst = np.r_[self.j, self.i]
        dd = np.r_[self.dist, self.dist]
        order = np.lexsort((dst, dd, src))
        src, dst, dd = src[order], dst[order], dd[order]
        cnt = np.bincount(src, minlength=self.P)
        start = np.cumsum(cnt) - cnt
        self._key = src * self.P + dst
        self._rank = np.arange(len(src)) - start[src]
        order = np.argsort(self._key, kind="stable")
        self._key, self._rank = self._key[order], self._rank[order]
        self.nearest = np.full(self.P, np.inf)
        has = cnt > 0
        self.nearest[has] = dd[start[has]]
        self.hood = components(self.P, self.i, self.j)

    def _row(self, a):
        row = np.linalg.norm(self.xy[a] - self.xy, axis=1)
        row[a] = np.inf
        return row

    def ranks(self, i, j):
        """``rank[i, j]`` of each pair (directed)."""
        key = i * self.P + j
        at = np.searchsorted(self._key, key)
        at = np.minimum(at, max(len(self._key) - 1, 0))
        found = (self._key[at] == key) if len(self._key) else np.zeros(len(key), bool)
        out = np.where(found, self._rank[at] if len(self._key) else 0, 0)
        for k in np.flatnonzero(~found):
            row = self._row(i[k])
            dij = row[j[k]]
            out[k] = np.count_nonzero(row < dij) + np.count_nonzero(row[: j[k]] == dij)
        return out

    def nearest_of(self, people):
        """Each person's nearest-neighbour distance (computed where unknown)."""
        for a in np.unique(people):
            if not np.isfinite(self.nearest[a]):
                self.nearest[a] = self._row(a).min()
        return self.nearest


def pair_targets(frame) -> np.ndarray:
    """1 for each pair (in :func:`pair_features` order) in the same true group of two or more."""
    lab = frame.group_labels()
    i, j = np.triu_indices(frame.n_people, 1)
    return ((lab[i] == lab[j]) & (lab[i] >= 0)).astype(int)


def _cut(frames, probabilities, threshold: float) -> list:
    """Each frame's groups: its average-linkage tree cut at ``threshold``."""
    return [labels_to_groups(f.ids, average_link(f.n_people, p, threshold)) for f, p in zip(frames, probabilities)]


def _together_keys(labels, P: int) -> np.ndarray:
    """``i * P + j`` (i < j) of every pair that some partition of ``labels`` puts in one
    group (with repeats), all partitions at once."""
    if not len(labels) or P < 2:
        return np.zeros(0, dtype=np.int64)
    lab = np.stack([np.asarray(x, dtype=np.int64) for x in labels])
    group = (np.arange(len(lab))[:, None] * P + lab).reshape(-1)   # (setting, label) as one number
    person = np.tile(np.arange(P), len(lab))
    order = np.lexsort((person, group))                           # by group, people ascending
    g, who = group[order], person[order]
    start = np.r_[0, np.flatnonzero(np.diff(g)) + 1]
    size = np.diff(np.r_[start, len(g)])
    end = np.repeat(start + size, size)                           # each entry's group end
    later = end - np.arange(len(g)) - 1                           # people after it in its group
    first = np.repeat(np.arange(len(g)), later)
    step = np.arange(len(first)) - np.repeat(np.cumsum(later) - later, later)
    return who[first] * P + who[first + 1 + step]


def _link_by_component(P: int, i, j, prob, thr: float, score=None) -> np.ndarray:
    """Partition labels of average linkage at ``thr``, run on each connected component of
    the pairs above the cut (less 1e-9): a pair of different components is below the cut,
    so no average across components can pass it, and each component's merges are the
    whole frame's. ``(i, j, prob)``: the pairs known, sorted by ``i * P + j``; ``score(gi,
    gj)`` gives the probabilities of a component's pairs that are not among them."""
    if P == 0:
        return np.zeros(0, dtype=np.int64)
    edge = prob > thr - 1e-9
    comp = components(P, i[edge], j[edge])
    part = np.empty(P, dtype=np.int64)
    nxt = 0
    order = np.argsort(comp, kind="stable")
    cut = np.flatnonzero(np.diff(comp[order])) + 1
    key = i * P + j
    for m in np.split(order, cut):
        if len(m) == 1:
            part[m] = nxt
            nxt += 1
            continue
        m = np.sort(m)
        a, b = triu_pairs(len(m))
        gi, gj = m[a], m[b]
        want = gi * P + gj
        at = np.minimum(np.searchsorted(key, want), len(key) - 1)
        miss = key[at] != want
        pk = prob[at]
        if miss.any():  # pairs of one component not known (beyond the pair reach): scored now
            pk[miss] = score(gi[miss], gj[miss])
        lab = average_link(len(m), pk, thr)
        part[m] = lab + nxt
        nxt += int(lab.max()) + 1
    return part


class _Forest:
    """The trees of a fitted binary :class:`~sklearn.ensemble.HistGradientBoostingClassifier`
    in flat arrays, evaluated with numpy: the same probabilities (to rounding), without
    the per-call thread-pool overhead that dominates a frame of a few dozen pairs. These
    arrays are what a checkpoint stores (no pickled estimator).

    Every node of every tree gets one global index; a leaf points to itself on both sides
    (with an infinite threshold), so all trees descend together, one level a step.
    """

    ARRAYS = ("feature", "threshold", "left", "right", "value", "roots")

    def __init__(self, feature, threshold, left, right, value, roots, depth: int, baseline: float):
        # contiguous int64 / float64: what the C walk reads (ospace_lib._speedups.forest_leaves)
        self.feature = np.ascontiguousarray(feature, dtype=np.int64)
        self.threshold = np.ascontiguousarray(threshold, dtype=np.float64)
        self.left = np.ascontiguousarray(left, dtype=np.int64)
        self.right = np.ascontiguousarray(right, dtype=np.int64)
        self.value = np.asarray(value, dtype=np.float64)
        self.roots = np.ascontiguousarray(roots, dtype=np.int64)
        self.depth = int(depth)
        self.baseline = float(baseline)

    @classmethod
    def from_classifier(cls, clf) -> "_Forest":
        trees = [it[0] for it in clf._predictors]
        if getattr(clf, "n_trees_per_iteration_", 1) != 1 or any(t.nodes["is_categorical"].any() for t in trees):
            raise ValueError("only binary classifiers on numeric features can be compiled")
        feature, threshold, left, right, value, roots = [], [], [], [], [], []
        base = 0
        for t in trees:
            nd = t.nodes
            leaf = nd["is_leaf"].astype(bool)
            own = np.arange(len(nd)) + base
            roots.append(base)
            feature.append(np.where(leaf, 0, nd["feature_idx"]))
            threshold.append(np.where(leaf, np.inf, nd["num_threshold"]))
            left.append(np.where(leaf, own, nd["left"].astype(np.intp) + base))
            right.append(np.where(leaf, own, nd["right"].astype(np.intp) + base))
            value.append(np.where(leaf, nd["value"], 0.0))
            base += len(nd)
        return cls(np.concatenate(feature), np.concatenate(threshold), np.concatenate(left),
                   np.concatenate(right), np.concatenate(value), roots,
                   max(t.nodes["depth"].max() for t in trees),
                   np.asarray(clf._baseline_prediction).reshape(-1)[0])

    def arrays(self) -> dict:
        return {k: getattr(self, k) for k in self.ARRAYS}

    @classmethod
    def from_arrays(cls, arrays: dict, depth, baseline, n_features: int, where="") -> "_Forest":
        """The forest of a checkpoint's arrays, refused unless every index is in range and
        every child comes after its parent (a leaf points to itself), as the trees are written."""
        kinds = {"feature": "i", "threshold": "f", "left": "i", "right": "i", "value": "f", "roots": "i"}
        wrong = [f"{k} ({arrays[k].dtype.name})" for k, kind in kinds.items() if arrays[k].dtype.kind != kind]
        if wrong:
            raise ValueError(f"{where}: tree arrays of the wrong type: {', '.join(wrong)} (indices are integers, "
                             "thresholds and values floats)")
        if isinstance(depth, bool) or not isinstance(depth, int) or isinstance(baseline, bool) \
                or not isinstance(baseline, (int, float)):
            raise ValueError(f"{where}: the forest's depth must be a whole number and its baseline a number, "
                             f"got {depth!r} and {baseline!r}")
        f = cls(*(arrays[k] for k in cls.ARRAYS), depth, baseline)
        n = len(f.feature)
        ok = (all(getattr(f, k).ndim == 1 and len(getattr(f, k)) == n for k in ("threshold", "left", "right", "value"))
              and f.roots.ndim == 1 and len(f.roots) > 0 and 0 < f.depth < 64 and np.isfinite(f.baseline)
              and all(np.all((a >= 0) & (a < n)) for a in (f.left, f.right, f.roots))
              and all(np.all((a == np.arange(n)) | (a > np.arange(n))) for a in (f.left, f.right))
              and np.all((f.feature >= 0) & (f.feature < n_features)) and np.all(np.isfinite(f.value))
              and not np.any(np.isnan(f.threshold)))
        if not ok:
            raise ValueError(f"{where}: the tree arrays are inconsistent (lengths, indices or values)")
        deepest = f._deepest()
        if deepest != f.depth:     # the walk stops at depth: a smaller one would stop inside the trees
            raise ValueError(f"{where}: the forest's depth is {f.depth}, its trees' {deepest}")
        return f

    def _deepest(self) -> int:
        """How many steps the deepest tree takes from its root to a leaf (at most 64)."""
        node = np.unique(self.roots)
        for level in range(64):
            inner = node[self.left[node] != node]
            if not len(inner):
                return level
            node = np.unique(np.concatenate([self.left[inner], self.right[inner]]))
        return 64

    def predict_proba1(self, X) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        if not np.all(np.isfinite(X)):
            raise ValueError("pair features must be finite")
        node = self.leaves(X)
        raw = self.baseline + self.value[node].sum(axis=1)
        with np.errstate(over="ignore"):  # exp overflows to inf for very negative raw scores: p = 0
            return 1.0 / (1.0 + np.exp(-raw))

    #: Below this many (row, tree) descents, numpy's level-by-level walk beats calling
    #: the compiled walker once a tree (about 10 us a call): a frame of a few people.
    SMALL_WALK = 6000

    def leaves(self, X) -> np.ndarray:
        """The leaf (global node index) each row of ``X`` reaches in each tree, (n, trees).

        Small inputs descend level by level in numpy (all trees together, the deeper
        trees only as long as they need); larger ones with scikit-learn's compiled tree
        walker where it is there (a tree's nodes handed over as its predictor records,
        each leaf's "value" being the leaf's own index, so the walk returns which leaf,
        not what it holds). Both take ``x <= threshold`` to the left, so the leaves, and
        the probabilities summed from them, are the same bits either way."""
        n, F = X.shape
        if speedups is not None:  # the C walk: every tree in one call, the same leaves
            out = np.empty((n, len(self.roots)), dtype=np.int64)
            speedups.forest_leaves(X, self.feature, self.threshold, self.left, self.right, self.roots, self.depth, out)
            return out
        walkers = self._walkers() if n * len(self.roots) > self.SMALL_WALK else None
        if walkers is not None and n:
            walk, trees, empty, fmap = walkers
            by_tree = np.empty((len(trees), n))  # one contiguous row a tree, then transposed once
            for t, nodes in enumerate(trees):
                walk(nodes, X, empty, empty, fmap, 1, by_tree[t])
            return by_tree.T.astype(np.int64, order="C")
        order, roots, active, child = self._levels()
        flat = X.reshape(-1)
        offset = (np.arange(n) * F)[:, None]
        node = np.tile(roots, (n, 1))
        for k in active:  # level L: the k trees deeper than L (deepest first)
            c = node[:, :k]
            node[:, :k] = child[2 * c + (flat[offset + self.feature[c]] > self.threshold[c])]
        out = np.empty_like(node)
        out[:, order] = node
        return out

    def _levels(self):
        """The trees deepest first, their roots, how many are deeper than each level, and
        each node's two children side by side (for the numpy walk)."""
        cached = getattr(self, "_level_cache", None)
        if cached is None:
            left, right = self.left.tolist(), self.right.tolist()
            tree_depth = []
            for r in self.roots.tolist():
                deepest, stack = 0, [(r, 0)]
                while stack:
                    a, d = stack.pop()
                    deepest = max(deepest, d)
                    if left[a] != a and d < self.depth:  # a leaf points to itself
                        stack += [(left[a], d + 1), (right[a], d + 1)]
                tree_depth.append(deepest)
            tree_depth = np.asarray(tree_depth, dtype=np.int64)
            order = np.argsort(-tree_depth, kind="stable")
            active = [int(np.count_nonzero(tree_depth > L)) for L in range(int(tree_depth.max(initial=0)))]
            child = np.stack([self.left, self.right], axis=1).reshape(-1)
            cached = self._level_cache = (order, self.roots[order], active, child)
        return cached

    def _walkers(self):
        cached = getattr(self, "_walker_cache", None)
        if cached is None:
            cached = self._walker_cache = (_compiled_walkers(self) or False)
        return cached or None


def _compiled_walkers(forest):
    """scikit-learn's compiled tree walker and each tree as its node records, or None
    where that private interface is missing or the trees are not laid out one after
    another (then :meth:`_Forest.leaves` walks in numpy)."""
    try:
        from sklearn.ensemble._hist_gradient_boosting._predictor import _predict_from_raw_data
        from sklearn.ensemble._hist_gradient_boosting.common import PREDICTOR_RECORD_DTYPE
    except ImportError:  # pragma: no cover - another scikit-learn
        return None
    roots = forest.roots.tolist()
    ends = roots[1:] + [len(forest.feature)]
    trees = []
    for r, e in zip(roots, ends):
        own = np.arange(r, e)
        left, right = forest.left[r:e], forest.right[r:e]
        leaf = left == own
        inside = lambda a: np.all((a >= r) & (a < e))  # noqa: E731
        if e <= r or not (inside(left) and inside(right)) or np.any(leaf != (right == own)):
            return None
        nodes = np.zeros(e - r, dtype=PREDICTOR_RECORD_DTYPE)
        nodes["value"] = own
        nodes["feature_idx"] = forest.feature[r:e]
        nodes["num_threshold"] = forest.threshold[r:e]
        nodes["left"] = left - r
        nodes["right"] = right - r
        nodes["is_leaf"] = leaf
        trees.append(nodes)
    F = int(forest.feature.max()) + 1 if len(forest.feature) else 1
    return (_predict_from_raw_data, trees, np.zeros((0, 8), dtype=np.uint32),
            np.zeros(max(F, 1), dtype=np.uint32))


class FeatureCache:
    """Pair features of frames, computed once (GCFF runs are the costly part).

    Pass one to :meth:`AffinityDetector.fit`, :meth:`~AffinityDetector.tune` and
    :meth:`~AffinityDetector.frame_probabilities` when several detectors see the same
    frames; frames are keyed by identity, so keep the frames alive while it is in use.
    """

    def __init__(self):
        self._store = {}

    def __len__(self):
        return len(self._store)

    def features(self, frame, gcff_grid, gcff_iter: int = 10) -> np.ndarray:
        key = (id(frame), tuple(gcff_grid), gcff_iter)
        hit = self._store.get(key)
        if hit is None or hit[0] is not frame:
            hit = (frame, pair_features(*frame_positions(frame), gcff_grid, gcff_iter, validate=False)[0])
            self._store[key] = hit
        return hit[1]


@register_kind(CHECKPOINT_KIND)
class AffinityDetector(Detector):
    """A group detector that learns which pairs of people share an o-space.

    Parameters
    ----------
    max_iter : int, default 200
        Boosting rounds of the pair classifier.
    learning_rate : float, default 0.1
    stride : float, default 0.7
        Metres in front of each person where their o-space proposal lies; a group's
        reported centre is the mean of its members' proposals.
    gcff_grid : sequence of (stride, mdl), default :data:`GCFF_GRID`
        GCFF settings whose co-memberships are pair features.
    gcff_iter : int, default 10
        GCFF's ``max_iter`` for those features.
    seed : int, default 0

    Attributes
    ----------
    thresholds_ : dict
        The cut of the average-linkage tree for each T (``"2/3"``, ``"1"``), tuned on
        validation frames by :meth:`fit`; 0.5 when no validation frames were given.
    T : str
        Which threshold :meth:`predict` and friends use (default ``"2/3"``; set it to switch).
    calibration_ : dict or None
        A per-room calibration of the pair probabilities (:meth:`adapt`,
        :func:`~ospace_lib.beyond.adapt.fit_calibration`); None for the trees' own.
    """

    CHECKPOINT_KIND = CHECKPOINT_KIND

    def __init__(self, max_iter: int = 200, learning_rate: float = 0.1, stride: float = 0.7,
                 gcff_grid=GCFF_GRID, gcff_iter: int = 10, seed: int = 0):
        self.max_iter = check_whole(max_iter, "max_iter")
        self.learning_rate = check_number(learning_rate, "learning_rate")
        self.stride = check_number(stride, "stride")
        grid = tuple((float(s), float(m)) for s, m in gcff_grid)
        # the value given is kept where it already is this tuple, so that scikit-learn's
        # ``clone`` finds its own parameter back (it checks identity)
        self.gcff_grid = gcff_grid if same_exactly(gcff_grid, grid) else grid
        self.gcff_iter = check_whole(gcff_iter, "gcff_iter")
        self.seed = check_whole(seed, "seed", 0, 2 ** 32 - 1)      # what scikit-learn's random_state takes
        if not (self.max_iter >= 1 and 0 < self.learning_rate < np.inf and 0 < self.stride < np.inf
                and self.gcff_iter >= 1 and self.gcff_grid
                and all(0 < v < np.inf for setting in self.gcff_grid for v in setting)):
            raise ValueError("max_iter and gcff_iter must be at least 1, and learning_rate, stride and every "
                             f"GCFF setting of gcff_grid positive finite numbers; got max_iter={self.max_iter}, "
                             f"learning_rate={self.learning_rate}, stride={self.stride}, gcff_iter={self.gcff_iter}, "
                             f"gcff_grid={self.gcff_grid}")
        self.classifier_ = None
        self._forest = None
        self.thresholds_ = {"2/3": 0.5, "1": 0.5}
        self.history = {}
        self.calibration_ = None

    def __repr__(self):
        return (f"AffinityDetector(max_iter={self.max_iter}, learning_rate={self.learning_rate}, "
                f"stride={self.stride}, seed={self.seed}, thresholds={self.thresholds_})")

    # ------------------------------------------------------------------ training
    def fit(self, frames: Sequence, val_frames: Sequence = (), progress: bool = False,
            cache: FeatureCache | None = None) -> "AffinityDetector":
        """Train the pair classifier on annotated ``frames``; tune the cut on ``val_frames``."""
        from sklearn.ensemble import HistGradientBoostingClassifier

        frames = check_annotated([f for f in as_frames(frames) if f.n_people >= 2], "cannot train on it")
        val_frames = as_frames(() if val_frames is None else val_frames)
        if not frames:
            raise ValueError("no annotated frames with two or more people to train on")
        X = np.vstack([self._features(f, cache) for f in frames])
        y = np.concatenate([pair_targets(f) for f in frames])
        if len(np.unique(y)) < 2:
            raise ValueError("the training frames need pairs both in and out of groups")
        self.classifier_ = HistGradientBoostingClassifier(
            max_iter=self.max_iter, learning_rate=self.learning_rate, random_state=self.seed).fit(X, y)
        self._forest = _Forest.from_classifier(self.classifier_)
        self.calibration_ = None
        self.thresholds_ = {"2/3": 0.5, "1": 0.5}      # a refit forgets the old cuts (the validation frames re-tune them)
        self.history = {"train_frames": len(frames), "train_pairs": int(len(y)), "positive_pairs": int(y.sum())}
        if progress:
            print(f"affinity: {len(y)} pairs from {len(frames)} frames", file=sys.stderr, flush=True)
        if val_frames:
            self.tune(val_frames, cache)
        return self

    def tune(self, frames: Sequence, cache: FeatureCache | None = None) -> dict:
        """Choose each T's threshold by F1 on annotated ``frames``; returns ``{T: {thr: F1}}``.

        This detector's cuts change in place (the step of :meth:`fit` that reads the
        validation frames), unlike ``GCFF.tune``, which returns a new GCFF: for a new
        detector tuned to a room, leaving this one as it is, use :meth:`adapt`.
        """
        frames = check_annotated(frames, "the cut is tuned on labelled frames")
        if not frames:
            raise ValueError("no frames to tune the cut on")
        truth = [f.groups for f in frames]
        probs = self.frame_probabilities(frames, cache)
        table = {"2/3": {}, "1": {}}
        for thr in THRESHOLDS:
            s = score_both(truth, _cut(frames, probs, thr))
            for T in table:
                table[T][float(thr)] = s[f"T={T}"].f1
        for T, sc in table.items():
            # the best F1; ties go to the threshold nearest 0.5
            self.thresholds_[T] = max(sc, key=lambda t: (round(sc[t], 9), -abs(t - 0.5)))
        self.history["tuning"] = {T: {str(k): round(v, 4) for k, v in sc.items()} for T, sc in table.items()}
        return table

    # ------------------------------------------------------------------ prediction
    def _features(self, frame, cache=None):
        if cache is not None:
            return cache.features(frame, self.gcff_grid, self.gcff_iter)
        return pair_features(*frame_positions(frame), self.gcff_grid, self.gcff_iter, validate=False)[0]

    def _fitted(self):
        if self._forest is None:
            raise RuntimeError("this AffinityDetector is not fitted yet: call fit() or load a checkpoint")

    def _probabilities(self, X) -> np.ndarray:
        self._fitted()
        if not len(X):
            return np.zeros(0)
        p = self._forest.predict_proba1(X)
        if self.calibration_ is not None:  # a room's calibration (adapt): the GCFF columns end X
            from .adapt import apply_calibration

            p = apply_calibration(self.calibration_, p, X[:, X.shape[1] - len(self.gcff_grid):])
        return p

    # ------------------------------------------------------------------ a new room
    def adapt(self, frames, T=None, cache: FeatureCache | None = None) -> "AffinityDetector":
        """A new detector for the room of annotated ``frames`` (a few are enough; this one
        is left unchanged): the pair probabilities calibrated for the room (logistic on
        their logit and the GCFF co-memberships, ridge towards no change), then each T's
        cut re-tuned on the frames. The ridge is chosen by the frames' own F1 from
        :data:`~ospace_lib.beyond.adapt.ADAPT_RIDGES`, whose last is no calibration: a few
        frames often choose that, and then only the cuts move (``history["adapted"]["ridge"]``
        is None). See :func:`ospace_lib.beyond.adapt.adapt`.
        ``T`` sets the new detector's :attr:`T`."""
        from .adapt import adapt

        return adapt(self, frames, T=T, cache=cache)

    def calibrate(self, frames, T=None, cache: FeatureCache | None = None) -> "AffinityDetector":
        """A new detector whose cuts are chosen from unlabelled ``frames`` of a room alone
        (this one is left unchanged): the cut at which the groups agree best with GCFF
        over its grid of settings. See :func:`ospace_lib.beyond.adapt.calibrate`."""
        from .adapt import calibrate

        return calibrate(self, frames, T=T, cache=cache)

    def pair_probabilities(self, xy, yaw) -> np.ndarray:
        """Probability that each pair (``numpy.triu_indices`` order) shares a group."""
        self._fitted()
        return self._probabilities(pair_features(xy, yaw, self.gcff_grid, self.gcff_iter)[0])

    def frame_probabilities(self, frames: Sequence, cache: FeatureCache | None = None) -> list:
        """:meth:`pair_probabilities` of each frame (a ValueError names the frame's timestamp)."""
        from ..validation import _which

        self._fitted()
        out = []
        for f in frames:
            try:
                out.append(self._probabilities(self._features(f, cache)))
            except ValueError as e:
                raise ValueError(_which(f, str(e))) from None
        return out

    def _check_T(self, T: str) -> str:
        if T not in self.thresholds_:
            raise ValueError(f"no threshold for T={T!r}; have {sorted(self.thresholds_)}")
        return T

    def use_threshold(self, T: str) -> "AffinityDetector":
        """Deprecated: set ``det.T = T`` instead."""
        warnings.warn("AffinityDetector.use_threshold(T) is deprecated: set det.T = T",
                      DeprecationWarning, stacklevel=2)
        self.T = T
        return self

    def predict_labels(self, xy, yaw, T: str | None = None) -> np.ndarray:
        """Deprecated: partition labels of one frame (people alone have a label of their own);
        ``predict(xy, yaw).labels`` has the contract's labels (-1 alone)."""
        warnings.warn("AffinityDetector.predict_labels is deprecated: use predict(xy, yaw).labels",
                      DeprecationWarning, stacklevel=2)
        xy, yaw = check_positions(xy, yaw)
        return self._partition(xy, yaw, self._resolve_T(T))[0]

    #: The cuts :meth:`tune`, :meth:`adapt` and :meth:`calibrate` choose from.
    CUTS = THRESHOLDS

    #: Score and cluster neighbourhood by neighbourhood (the same groups; see :meth:`predict`).
    #: ``False``: every pair of the frame, as before the split.
    split = True

    def _partition(self, xy, yaw, T: str) -> tuple[np.ndarray, np.ndarray]:
        """Average-linkage labels of checked arrays, and the pair probabilities
        (``numpy.triu_indices`` order; without the split only)."""
        self._fitted()
        X = pair_features(xy, yaw, self.gcff_grid, self.gcff_iter, validate=False, split=False)[0]
        prob = self._probabilities(X)
        return average_link(len(xy), prob, self.thresholds_[T]), prob

    def _split_partition(self, xy, yaw, thresholds) -> tuple[list, tuple]:
        """Average-linkage labels of checked arrays for each threshold, and the pairs
        scored ``(i, j, p)``, neighbourhood by neighbourhood (see :meth:`predict`)."""
        self._fitted()
        P = len(xy)
        if P < 2:
            e = np.zeros(0, dtype=np.int64)
            return [np.arange(P)] * len(thresholds), (e, e, np.zeros(0))
        if P <= SMALL_FRAME:  # a few people: every pair scored, as on the whole frame
            labels = _gcff_labels(xy, yaw, self.gcff_grid, self.gcff_iter)
            X, i, j = _frame_rows(xy, yaw, labels)
            prob = self._probabilities(X)
            return [average_link(P, prob, thr) for thr in thresholds], (i, j, prob)
        hood = _Neighbours(xy, PAIR_REACH)
        labels = _gcff_labels(xy, yaw, self.gcff_grid, self.gcff_iter, hood=hood.hood)
        # the pairs scored: closer than PAIR_REACH, or together in some GCFF setting
        key = np.unique(np.concatenate([hood.i * P + hood.j, _together_keys(labels, P)]))
        i, j = key // P, key % P
        prob = self._pair_prob(xy, yaw, i, j, hood, labels)
        out, late = [], []
        for thr in thresholds:
            out.append(self._link(xy, yaw, i, j, prob, hood, labels, thr, late))
        if late:  # pairs beyond PAIR_REACH that linkage needed, scored on the way: reported too
            key = np.concatenate([i * P + j] + [a * P + b for a, b, _ in late])
            key, first = np.unique(key, return_index=True)
            prob = np.concatenate([prob] + [p for _, _, p in late])[first]
            i, j = key // P, key % P
        return out, (i, j, prob)

    def _pair_prob(self, xy, yaw, i, j, hood, labels):
        near = hood.nearest_of(np.r_[i, j])
        X = _pair_rows(xy, yaw, i, j, hood.ranks(i, j), hood.ranks(j, i), near, _people_around(hood.hood, i, j),
                       labels)
        return self._probabilities(X)

    def _link(self, xy, yaw, i, j, prob, hood, labels, thr, late=None):
        """:func:`_link_by_component` of the pairs scored, the pairs of one component
        beyond the reach scored on demand; ``late`` (a list) receives their ``(i, j, p)``."""
        def score(gi, gj):
            p = self._pair_prob(xy, yaw, gi, gj, hood, labels)
            if late is not None:
                late.append((gi, gj, p))
            return p

        return _link_by_component(len(xy), i, j, prob, thr, score)

    def _detect(self, xy, yaw, T, room=None) -> Detection:
        # room: pair affinities use no room map
        P = len(xy)
        if P > MAX_AFFINITY_PEOPLE:
            raise ValueError(f"{P} people: predict's (P, P) affinity would take {P * P * 8 / 1e9:.1f} GB (it takes "
                             f"at most {MAX_AFFINITY_PEOPLE} people); predict_frames gives the groups without it")
        aff = np.eye(P)
        if self.split:
            (part,), (i, j, prob) = self._split_partition(xy, yaw, [self.thresholds_[T]])
        else:
            part, prob = self._partition(xy, yaw, T)
            i, j = np.triu_indices(P, 1)
        aff[i, j] = aff[j, i] = prob
        return Detection.from_partition(part, proposal_centres(xy, yaw, self.stride), {"affinity": aff})

    def predict(self, xy, yaw, *, T=None, room=None) -> Detection:
        """Groups in one frame (see :meth:`ospace_lib.detection.Detector.predict`).

        Positions may be in any floor frame (only relative positions count); ``room`` is
        accepted for the common interface and unused. Each group's centre is the mean of
        its members' o-space proposals, :attr:`stride` metres in front of them;
        ``extras["affinity"]`` holds the (P, P) same-group probabilities (1 on the diagonal).

        A frame of up to :data:`SMALL_FRAME` people is scored whole: every pair, one
        average linkage, the whole frame's computation (GCFF solved for all settings in
        one pass). Larger frames, by neighbourhoods (:attr:`split`, default): only the pairs closer than
        :data:`PAIR_REACH` (6 m) and the pairs some GCFF setting of the features puts
        together are scored, and the pairs farther apart that linkage needs (``extras["affinity"]``
        is 0 for the others); GCFF runs
        neighbourhood by neighbourhood (its exact split); the frame-level features are
        those of the whole frame (``n_people`` counts the pair's neighbourhood, neighbour
        ranks and the nearest neighbour are found among the people within reach, where
        they lie, or on the whole row of distances); and average linkage runs on each connected
        component of the pairs above the cut. Each of these gives the whole frame's
        numbers bit for bit, but one: a pair not scored is taken to be below the cut.
        That is not provable from the trees (their leaves allow high scores at any
        distance), so it is measured: on every annotated frame of the four datasets no
        pair 6 m or more apart scores above 0.002 (the cuts are 0.4 and 0.5), and the
        groups are those of the whole-frame computation on every frame
        (``tests/test_neighbourhoods.py``). ``det.split = False`` scores every pair.
        """
        return super().predict(xy, yaw, T=T, room=room)

    def cut(self, T=None) -> float:
        """The probability a pair must exceed to be linked, for ``T`` (default :attr:`T`)."""
        self._fitted()
        return float(self.thresholds_[self._resolve_T(T)])

    def groups_from_affinity(self, affinity, T=None) -> list[tuple[int, ...]]:
        """The groups (row indices, two or more) of a (P, P) matrix of pair probabilities,
        cut as :meth:`predict` cuts its own: average linkage at :meth:`cut`, run on each
        connected component of the pairs above it. On ``predict(xy, yaw).extras["affinity"]``
        this gives the groups of ``predict(xy, yaw).groups``, as tuples; a caller may change the matrix first
        (:class:`~ospace_lib.tracking.GroupTracker` does, for its hysteresis)."""
        A = np.asarray(affinity, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"affinity must be a square (P, P) matrix, got shape {A.shape}")
        if not np.all(np.isfinite(A)):
            raise ValueError("affinity has NaN or infinite entries")
        P = len(A)
        i, j = triu_pairs(P)
        part = _link_by_component(P, i, j, A[i, j], self.cut(T))
        return sorted(tuple(int(x) for x in g) for g in labels_to_groups(np.arange(P), part))

    def predict_groups(self, frame, T: str | None = None) -> list[tuple[int, ...]]:
        """Deprecated: ``predict_frames([frame])[0]``."""
        warnings.warn("AffinityDetector.predict_groups is deprecated: use predict_frames([frame])[0]",
                      DeprecationWarning, stacklevel=2)
        return self.predict_frames([frame], T=T)[0]

    def predict_frames(self, frames, T=None, probabilities: Sequence | None = None) -> list:
        """Each frame's groups as tuples of ids (a :class:`~ospace_lib.Dataset` or a sequence of frames).

        ``probabilities`` (from :meth:`frame_probabilities`) saves recomputing them when
        the same frames are cut for both T.
        """
        T = self._resolve_T(T)
        frames = as_frames(frames)
        if probabilities is None and self.split:
            from ..validation import _which

            out = []
            for f in frames:
                try:
                    xy, yaw = frame_positions(f)
                    (part,), _ = self._split_partition(xy, yaw, [self.thresholds_[T]])
                except ValueError as e:
                    raise ValueError(_which(f, str(e))) from None
                out.append(labels_to_groups(f.ids, part))
            return out
        if probabilities is None:
            probabilities = self.frame_probabilities(frames)
        return _cut(frames, probabilities, self.thresholds_[T])

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> Path:
        """Write a checkpoint (:mod:`ospace_lib.checkpoint`): the trees as flat arrays and a
        manifest with the hyper-parameters, the feature names and the tuned thresholds."""
        import sklearn

        self._fitted()
        manifest = {"params": self.get_params(), "features": list(self.feature_names),
                    "thresholds": dict(self.thresholds_), "T": self.T, "history": self.history,
                    "forest": {"depth": self._forest.depth, "baseline": self._forest.baseline},
                    "trained_with": {"scikit-learn": sklearn.__version__}}
        if self.calibration_ is not None:
            manifest["calibration"] = self.calibration_
        return write_checkpoint(path, CHECKPOINT_KIND, manifest, self._forest.arrays())

    def get_params(self, deep: bool = True) -> dict:
        """Constructor parameters (scikit-learn's signature; ``type(det)(**det.get_params())``
        is an unfitted detector with them)."""
        return {"max_iter": self.max_iter, "learning_rate": self.learning_rate, "stride": self.stride,
                "gcff_grid": self.gcff_grid, "gcff_iter": self.gcff_iter, "seed": self.seed}

    @property
    def feature_names(self) -> tuple:
        """Names of the pair features, in column order."""
        return FEATURES[: len(FEATURES) - len(GCFF_GRID)] + tuple(f"gcff_{s}_{m}" for s, m in self.gcff_grid)

    @classmethod
    def from_checkpoint(cls, manifest: dict, arrays: dict, path="checkpoint") -> "AffinityDetector":
        """The detector of a checkpoint's manifest and arrays (as :func:`read_checkpoint` returns them)."""
        require(path, manifest, ("params", "features", "thresholds", "forest", "history"))
        det = build_detector(path, cls, manifest["params"])
        if list(manifest["features"]) != list(det.feature_names):
            raise CheckpointError(f"{path}: pair features {manifest['features']} are not this release's "
                                  f"{list(det.feature_names)}")
        thresholds = check_thresholds(path, manifest["thresholds"], T_KEYS)
        try:
            det._forest = _Forest.from_arrays(arrays, manifest["forest"].get("depth"),
                                              manifest["forest"].get("baseline"), len(det.feature_names), str(path))
        except (KeyError, TypeError, ValueError) as e:
            raise CheckpointError(str(e) if str(path) in str(e) else f"{path}: bad tree arrays ({e})") from None
        det.thresholds_ = thresholds
        det.T = manifest.get("T", "2/3")
        if not isinstance(manifest["history"], dict):
            raise CheckpointError(f"{path}: history must be a mapping, got {type(manifest['history']).__name__}")
        det.history = manifest["history"]
        cal = manifest.get("calibration")
        if cal is not None:
            ok = (isinstance(cal, dict) and set(cal) == {"intercept", "scale", "gcff"}
                  and isinstance(cal["gcff"], list) and len(cal["gcff"]) == len(det.gcff_grid)
                  and all(isinstance(v, (int, float)) and np.isfinite(v)
                          for v in [cal["intercept"], cal["scale"], *cal["gcff"]]))
            if not ok:
                raise CheckpointError(f"{path}: calibration must be intercept, scale and one gcff weight a "
                                      f"setting ({len(det.gcff_grid)}), finite numbers; got {cal!r}")
            det.calibration_ = {"intercept": float(cal["intercept"]), "scale": float(cal["scale"]),
                                "gcff": [float(v) for v in cal["gcff"]]}
        return det

    @classmethod
    def pretrained(cls) -> "AffinityDetector":
        """Deprecated: ``ospace_lib.pretrained("affinity")``."""
        warnings.warn('AffinityDetector.pretrained() is deprecated: use ospace_lib.pretrained("affinity")',
                      DeprecationWarning, stacklevel=2)
        from ..registry import pretrained

        return pretrained("affinity")
