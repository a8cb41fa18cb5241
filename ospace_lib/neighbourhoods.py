"""Neighbourhoods: a frame split into groups of people within reach of each other.

People farther apart than a few metres cannot share an o-space, so a crowd falls apart
into *neighbourhoods*, the connected components of "closer than ``reach``", and the
costly parts of a detector (GCFF's graph cut, the pair features and their trees, the
clustering) can run on each neighbourhood instead of the whole frame. The cost then
grows with the number of people instead of its square (or worse).

This module has the geometry only; each detector uses it where the split is exact and
says how (see :class:`~ospace_lib.baselines.gcff.GCFF` and
:class:`~ospace_lib.beyond.affinity.AffinityDetector`):

* :func:`close_pairs` every pair of points closer than ``reach`` (a k-d tree, then the
  distances recomputed exactly as the detectors compute them);
* :func:`components` and :func:`neighbourhoods`: the connected components, numbered
  in order of their first member;
* :func:`predict_by_neighbourhood`: any :class:`~ospace_lib.detection.Detector` run on
  each neighbourhood of a frame and the groups put back together. For GCFF and the pair
  detector it changes nothing (they split internally, exactly); for the heatmap
  detectors it is an approximation that lets them see crowds larger than their slots;
* :func:`synthetic_crowd`: seeded crowds of any size for benchmarks and tests.
"""

from __future__ import annotations

import functools

import numpy as np

from .detection import Detection, Detector
from .validation import check_positions

#: Up to this many points :func:`close_pairs` measures every pair instead of building a tree.
_BRUTE_FORCE = 48

#: Up to this many edges :func:`components` runs a union-find in Python; more, scipy's
#: sparse-graph components (the two cost the same near 700 edges on one core).
_UNION_FIND_EDGES = 512

__all__ = ["close_pairs", "components", "neighbourhoods", "predict_by_neighbourhood", "synthetic_crowd"]


def close_pairs(points, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of ``points`` (N, 2) with ``|points[j] - points[i]| < reach``.

    The k-d tree (:class:`scipy.spatial.cKDTree`) proposes the pairs with a slightly
    larger radius; the distances are then recomputed as ``np.linalg.norm(points[j] -
    points[i])``, bit for bit what the pair features compute, and the pairs at or
    beyond ``reach`` dropped. Pairs come sorted by ``(i, j)``, as ``numpy.triu_indices``.

    Returns
    -------
    i, j : ndarray of int
    dist : ndarray of float
    """
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 2 or not reach > 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e.copy(), np.zeros(0)
    if len(points) <= _BRUTE_FORCE:  # every pair: cheaper than a tree for a few dozen points
        i, j = triu_pairs(len(points))
        dist = np.linalg.norm(points[j] - points[i], axis=1)
        keep = dist < reach
        return i[keep], j[keep], dist[keep]
    pairs = cKDTree(points).query_pairs(reach * (1 + 1e-9) + 1e-12, output_type="ndarray")
    if len(pairs) == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e.copy(), np.zeros(0)
    pairs = np.sort(pairs.astype(np.int64), axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    i, j = pairs[order, 0], pairs[order, 1]
    dist = np.linalg.norm(points[j] - points[i], axis=1)
    keep = dist < reach
    return i[keep], j[keep], dist[keep]


@functools.lru_cache(maxsize=256)
def _triu(n: int):
    i, j = np.triu_indices(n, 1)
    i.flags.writeable = False
    j.flags.writeable = False
    return i, j


def triu_pairs(n: int):
    """``numpy.triu_indices(n, 1)``, built once per ``n`` (read-only arrays)."""
    return _triu(int(n))


def components(n: int, i, j) -> np.ndarray:
    """Connected components of ``n`` nodes joined by the edges ``(i[k], j[k])``.

    Returns labels ``0..C-1`` numbered in order of each component's first (lowest) node.
    Up to :data:`_UNION_FIND_EDGES` edges a union-find in Python (a few microseconds an
    edge, no sparse matrix to build); more, :func:`scipy.sparse.csgraph.connected_components`
    (about 0.1 ms to set up, then far less an edge). Both give the same labels.
    """
    i = np.asarray(i, dtype=np.int64).reshape(-1)
    j = np.asarray(j, dtype=np.int64).reshape(-1)
    if len(i) > _UNION_FIND_EDGES:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        graph = coo_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(n, n))
        return _first_appearance(connected_components(graph, directed=False)[1])
    i, j = i.tolist(), j.tolist()
    parent = list(range(n))

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(i, j):  # union-find
        ra, rb = root(a), root(b)
        if ra != rb:
            if ra < rb:
                parent[rb] = ra
            else:
                parent[ra] = rb
    # every root is its component's lowest node, so numbering roots in order of first
    # appearance numbers the components by their first node
    out, num = [], {}
    for a in range(n):
        r = root(a)
        out.append(num.setdefault(r, len(num)))
    return np.asarray(out, dtype=np.int64)


def _first_appearance(lab) -> np.ndarray:
    """Labels renumbered ``0..C-1`` in order of first appearance."""
    lab = np.asarray(lab, dtype=np.int64)
    if len(lab) == 0:
        return lab
    _, first, inv = np.unique(lab, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inv.reshape(-1)]


def neighbourhoods(xy, yaw=None, reach: float = 6.0, stride: float = 0.0) -> np.ndarray:
    """Neighbourhood labels of one frame: people joined when closer than ``reach`` metres.

    Parameters
    ----------
    xy : array (P, 2)
        Positions in metres.
    yaw : array (P,), optional
        Orientations in radians; with ``stride`` > 0 the distances are those of the
        o-space proposals ``xy + stride * (cos yaw, sin yaw)`` instead of the positions.
    reach : float
        Metres.
    stride : float, default 0

    Returns
    -------
    ndarray of int (P,)
        ``0..C-1``, numbered in order of each neighbourhood's first person.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    pts = xy
    if stride:
        yaw = np.asarray(yaw, dtype=float).reshape(-1)
        pts = xy + stride * np.column_stack([np.cos(yaw), np.sin(yaw)])
    i, j, _ = close_pairs(pts, reach)
    return components(len(xy), i, j)


def predict_by_neighbourhood(detector: Detector, xy, yaw, reach: float = 6.0, *, T=None) -> Detection:
    """Run ``detector`` on each neighbourhood (:func:`neighbourhoods`) and join the groups.

    GCFF and the pair detector already split every frame internally, exactly (their
    groups do not change); this is for the detectors that see the whole scene at once,
    the heatmap networks, whose answer on a neighbourhood is *not* guaranteed to be
    their answer on the whole frame, but who cannot see more people than their slots
    (25 for ``pretrained("anyroom")``) or a room larger than their canvas. Each
    neighbourhood must fit the detector. ``extras`` of the parts are dropped; the
    result's extras say ``{"neighbourhoods": labels}``.
    """
    xy, yaw = check_positions(xy, yaw)
    hood = neighbourhoods(xy, yaw, reach)
    labels = np.full(len(xy), -1, dtype=np.int64)
    centres = {}
    nxt = 0
    for c in range(int(hood.max()) + 1 if len(hood) else 0):
        idx = np.flatnonzero(hood == c)
        if len(idx) < 2:
            continue
        d = detector.predict(xy[idx], yaw[idx], T=T)
        for k, g in enumerate(d.groups):
            labels[idx[g]] = nxt
            centres[nxt] = d.centres[k]
            nxt += 1
    part = np.where(labels >= 0, labels, nxt + np.arange(len(xy)))
    return Detection.from_partition(
        part, lambda groups: np.array([centres[int(labels[g[0]])] for g in groups]).reshape(-1, 2),
        {"neighbourhoods": hood})


def synthetic_crowd(n_people: int, spacing: float = 2.5, singles: float = 0.3, seed: int = 0):
    """A seeded crowd: conversational groups of 2 to 5 and people alone, on a jittered grid.

    Group (and singleton) centres sit on a square grid ``spacing`` metres apart, moved
    by up to a fifth of it; a group's members stand on a circle around its o-space
    centre (radius 0.55 m + 0.1 m a member), facing it give or take 0.15 rad, with 5 cm
    of position noise; a person alone faces anywhere. The grid grows with the crowd, so
    the density stays that of ``spacing`` (2.5 m: dense, about 0.4 people per m²;
    4 m: sparse).

    Returns
    -------
    xy : ndarray (P, 2), yaw : ndarray (P,), groups : list of list of int
        Groups (two or more, person indices) as built.
    """
    rng = np.random.default_rng(seed)
    sizes = []
    while sum(sizes) < n_people:
        sizes.append(1 if rng.random() < singles else int(rng.integers(2, 6)))
    sizes[-1] -= sum(sizes) - n_people
    if sizes[-1] == 0:
        sizes.pop()
    side = int(np.ceil(np.sqrt(len(sizes))))
    cells = rng.permutation(side * side)[: len(sizes)]
    xy, yaw, groups = [], [], []
    for s, cell in zip(sizes, cells):
        centre = (np.array([cell % side, cell // side], float) * spacing
                  + rng.uniform(-0.2, 0.2, 2) * spacing)
        if s == 1:
            xy.append(centre + rng.normal(0, 0.05, 2))
            yaw.append(rng.uniform(-np.pi, np.pi))
            continue
        r = 0.55 + 0.1 * s
        a0 = rng.uniform(0, 2 * np.pi)
        start = len(xy)
        for k in range(s):
            a = a0 + 2 * np.pi * k / s + rng.normal(0, 0.15)
            xy.append(centre + r * np.array([np.cos(a), np.sin(a)]) + rng.normal(0, 0.05, 2))
            yaw.append(a + np.pi + rng.normal(0, 0.15))
        groups.append(list(range(start, start + s)))
    yaw = (np.asarray(yaw) + np.pi) % (2 * np.pi) - np.pi
    return np.asarray(xy, float).reshape(-1, 2), yaw, groups
