"""From an o-space heatmap to groups: peaks, merging, proposals and assignment.

1. Non-maximum suppression: local maxima (3x3) of the heatmap at or above
   ``threshold`` are o-space candidates, refined to sub-cell positions by a parabola
   through each peak and its neighbours.
2. Candidates closer than ``min_dist`` are merged: the stronger one wins.
3. Each person proposes an o-space at ``position + stride * (cos yaw, sin yaw)``.
4. Each person joins the candidate nearest to their proposal if it lies within
   ``max_dist``; people on the same candidate form a group; the rest stand alone.

:func:`tune` grid-searches the three parameters on validation frames.
"""

from __future__ import annotations

import itertools
import numbers
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import ndimage

from .groups import labels_to_groups
from .metrics import T_CARD, _parse_T, match_frame
from .ospace import Grid, transactional_points

__all__ = ["Decoder", "find_peaks", "merge_candidates", "assign", "labels_to_groups", "tune",
           "DEFAULT_GRID"]

#: Values searched by :func:`tune` unless told otherwise.
DEFAULT_GRID = {
    "threshold": tuple(np.round(np.arange(0.10, 0.951, 0.05), 2)),
    "min_dist": tuple(np.round(np.arange(0.0, 2.01, 0.25), 2)),
    "max_dist": tuple(np.round(np.arange(0.4, 2.01, 0.1), 2)),
}


# A peak is at least as high as its four edge neighbours. (Also comparing the diagonal
# neighbours loses o-spaces of two groups standing one cell apart, diagonally.)
_FOOTPRINT = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


def find_peaks(hm, grid: Grid, threshold: float = 0.0, refine: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of a (ny, nx) heatmap at or above ``threshold``.

    Returns ``(centres (K, 2) metres, scores (K,))``, strongest first.
    """
    hm = np.asarray(hm, dtype=float)
    if hm.shape != grid.shape:
        raise ValueError(f"heatmap shape {hm.shape} does not match the grid {grid.shape}")
    if not np.all(np.isfinite(hm)):
        raise ValueError("heatmap has non-finite values")
    mx = ndimage.maximum_filter(hm, footprint=_FOOTPRINT, mode="constant", cval=-np.inf)
    rows, cols = np.nonzero((hm >= mx) & (hm >= threshold))
    scores = hm[rows, cols]
    rc = np.stack([rows, cols], axis=1).astype(float)
    if refine and len(rc):
        # a parabola through the log of the peak and its neighbours: exact for a Gaussian
        lh = np.log(np.maximum(hm, 1e-6))
        ny, nx = hm.shape
        for k, (r, c) in enumerate(zip(rows, cols)):
            for axis, (i, n) in enumerate(((r, ny), (c, nx))):
                if 0 < i < n - 1:
                    lo = lh[r - 1, c] if axis == 0 else lh[r, c - 1]
                    hi = lh[r + 1, c] if axis == 0 else lh[r, c + 1]
                    den = lo - 2 * lh[r, c] + hi
                    if den < 0:
                        rc[k, axis] += float(np.clip(0.5 * (lo - hi) / den, -0.5, 0.5))
    order = np.argsort(-scores, kind="stable")
    return grid.to_floor(rc[order]) if len(rc) else np.zeros((0, 2)), scores[order]


def merge_candidates(centres, scores, min_dist: float) -> tuple[np.ndarray, np.ndarray]:
    """Keep candidates strongest first, dropping any closer than ``min_dist`` to a kept one."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    scores = np.asarray(scores, dtype=float).reshape(-1)
    order = np.argsort(-scores, kind="stable")
    kept = []
    for k in order:
        if all(np.hypot(*(centres[k] - centres[j])) >= min_dist for j in kept):
            kept.append(k)
    kept = np.asarray(kept, dtype=int)
    return centres[kept].reshape(-1, 2), scores[kept]


def assign(xy, yaw, centres, stride: float, max_dist: float, proposals=None) -> np.ndarray:
    """Per-person candidate index (nearest to the person's proposal), -1 beyond ``max_dist``.

    The proposal is ``xy + stride * (cos yaw, sin yaw)`` unless ``proposals`` (P, 2) are
    given (a model that predicts each person's o-space). Candidates that end up with a
    single person do not make a group: that person gets -1.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    n = len(xy)
    if n == 0 or len(centres) == 0:
        return np.full(n, -1, dtype=int)
    prop = transactional_points(xy, yaw, stride) if proposals is None else np.asarray(proposals, float).reshape(-1, 2)
    d = np.linalg.norm(prop[:, None, :] - centres[None], axis=-1)
    lab = d.argmin(axis=1)
    lab[d[np.arange(n), lab] > max_dist] = -1
    return _drop_singletons(lab)


def _drop_singletons(lab):
    lab = lab.copy()
    vals, counts = np.unique(lab[lab >= 0], return_counts=True)
    for v in vals[counts < 2]:
        lab[lab == v] = -1
    return lab


@dataclass
class Decoder:
    """Heatmap + people -> groups, with the paper's three parameters and a stride.

    Parameters
    ----------
    grid : Grid
    stride : float
        Metres from a person to the o-space they propose (fitted on training frames).
    threshold : float
        Minimum heatmap value of a candidate o-space.
    min_dist : float
        Candidates closer than this (metres) are merged.
    max_dist : float
        A person joins the nearest candidate only within this distance (metres).
    refine : bool
        Sub-cell refinement of peaks.
    """

    grid: Grid
    stride: float
    threshold: float = 0.5
    min_dist: float = 1.0
    max_dist: float = 1.0
    refine: bool = True

    def __post_init__(self):
        for name, low, strict in (("stride", 0.0, True), ("threshold", -np.inf, False), ("min_dist", 0.0, False),
                                  ("max_dist", 0.0, True)):
            v = getattr(self, name)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) or not np.isfinite(v) \
                    or v < low or (strict and v == low):
                need = "a finite number" if low == -np.inf else f"a finite number {'>' if strict else '>='} {low:g}"
                raise ValueError(f"decoder {name} must be {need}, got {v!r}")
        if not isinstance(self.refine, (bool, np.bool_)):
            raise ValueError(f"decoder refine must be True or False, got {self.refine!r}")

    def candidates(self, hm) -> tuple[np.ndarray, np.ndarray]:
        c, s = find_peaks(hm, self.grid, self.threshold, self.refine)
        return merge_candidates(c, s, self.min_dist)

    def decode(self, hm, xy, yaw, proposals=None) -> tuple[np.ndarray, np.ndarray]:
        """Per-person labels (-1 alone) and the o-space centres of the groups found.

        ``proposals``: each person's proposed o-space (P, 2), default at ``stride``.
        """
        centres, _ = self.candidates(hm)
        lab = assign(xy, yaw, centres, self.stride, self.max_dist, proposals)
        used = np.unique(lab[lab >= 0])
        remap = {int(v): k for k, v in enumerate(used)}
        out = np.array([remap.get(int(v), -1) for v in lab], dtype=int)
        return out, centres[used].reshape(-1, 2)

    def groups(self, hm, frame, proposals=None) -> list[tuple[int, ...]]:
        lab, _ = self.decode(hm, frame.xy, frame.yaw, proposals)
        return labels_to_groups(frame.ids, lab)

    def params(self) -> dict:
        return {"stride": self.stride, "threshold": self.threshold, "min_dist": self.min_dist,
                "max_dist": self.max_dist, "refine": self.refine}


def _f1(pairs):
    p = np.mean([c.precision for c in pairs])
    r = np.mean([c.recall for c in pairs])
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def tune(heatmaps: Sequence, frames: Sequence, grid: Grid, stride: float, T=T_CARD,
         values: dict | None = None, smooth: bool = True, refine: bool = True,
         proposals: Sequence | None = None) -> tuple[Decoder, dict]:
    """Grid-search threshold, min_dist and max_dist for F1 at ``T`` on these frames.

    ``proposals`` (one (P, 2) array per frame) replaces the stride proposals, for a model
    that predicts each person's o-space.

    With ``smooth`` (the default) each setting is judged by the mean F1 over its
    neighbours in the grid (3x3x3), which prefers broad optima: settings picked on a few
    validation frames transfer badly when the optimum is a narrow spike.

    Returns the tuned :class:`Decoder` and ``{"f1": array over the grid, "values": ...,
    "best_f1": raw F1 of the chosen setting}``.
    """
    if len(heatmaps) != len(frames) or not frames:
        raise ValueError("need one heatmap per frame, and at least one frame")
    values = {**DEFAULT_GRID, **(values or {})}
    th, md, xd = (np.asarray(values[k], float) for k in ("threshold", "min_dist", "max_dist"))
    Tf = _parse_T(T)
    peaks = [find_peaks(h, grid, 0.0, refine) for h in heatmaps]
    props = ([transactional_points(f.xy, f.yaw, stride) for f in frames] if proposals is None
             else [np.asarray(p, float).reshape(-1, 2) for p in proposals])
    f1 = np.zeros((len(th), len(md), len(xd)))
    seen = {}
    for a, b in itertools.product(range(len(th)), range(len(md))):
        per_frame = []  # for each frame: (n,) nearest candidate and its distance
        for (c, s), p in zip(peaks, props):
            keep = s >= th[a]
            cc, _ = merge_candidates(c[keep], s[keep], md[b])
            if len(cc) and len(p):
                d = np.linalg.norm(p[:, None] - cc[None], axis=-1)
                nearest = d.argmin(axis=1)
                per_frame.append((nearest, d[np.arange(len(p)), nearest]))
            else:
                per_frame.append((np.zeros(len(p), int), np.full(len(p), np.inf)))
        for c_ in range(len(xd)):
            counts = []
            for k, ((nearest, dist), f) in enumerate(zip(per_frame, frames)):
                lab = np.where(dist <= xd[c_], nearest, -1)
                key = (k, lab.tobytes())  # many settings give the same labelling: score it once
                if key not in seen:
                    seen[key] = match_frame(f.groups, labels_to_groups(f.ids, _drop_singletons(lab)), Tf)
                counts.append(seen[key])
            f1[a, b, c_] = _f1(counts)
    judged = ndimage.uniform_filter(f1, size=3, mode="nearest") if smooth else f1
    # Ties (common: on few frames F1 is often flat along a parameter) go to the first
    # setting in search order -- smallest threshold, min_dist, max_dist. Rounding first
    # keeps the filter's float noise from breaking ties at random.
    a, b, c_ = np.unravel_index(int(np.argmax(np.round(judged, 9))), f1.shape)
    dec = Decoder(grid=grid, stride=float(stride), threshold=float(th[a]), min_dist=float(md[b]),
                  max_dist=float(xd[c_]), refine=refine)
    return dec, {"f1": f1, "values": {"threshold": th, "min_dist": md, "max_dist": xd},
                 "best_f1": float(f1[a, b, c_]), "judged_f1": float(judged[a, b, c_])}
