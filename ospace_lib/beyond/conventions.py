"""Where each dataset's annotators draw the line: pair geometry against "same group".

Every annotated pair of people of a frame has a distance and a mutual facing; its label
says whether the annotators put the two in one group. Across datasets the *same*
geometry is labelled differently (how close is close, how much facing is enough): that
is what a detector trained on some rooms cannot guess in a new one, and why its cut
has to move (:mod:`ospace_lib.beyond.adapt`).

* :func:`pair_geometry`: distance, facing and the label of every pair of some frames;
* :func:`together_rate`: the share of pairs labelled together, by distance;
* :func:`disputed_pairs`: pairs whose geometry one dataset labels one way while another
  dataset's pairs of the same geometry are mostly labelled the other way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..detection import as_frames

__all__ = ["PairGeometry", "pair_geometry", "together_rate", "disputed_pairs"]


@dataclass(frozen=True)
class PairGeometry:
    """The annotated pairs of some frames, one entry each (arrays of equal length).

    ``distance`` in metres; ``facing`` the mean of the two people's cosines towards
    each other (1: face to face, -1: back to back); ``together`` whether the annotation
    puts them in one group of two or more; ``frame`` and ``pair`` locate the pair (index
    of the frame in the sequence given, and the two people's indices in it)."""

    distance: np.ndarray
    facing: np.ndarray
    together: np.ndarray
    frame: np.ndarray
    pair: np.ndarray

    def __len__(self) -> int:
        return len(self.distance)


def pair_geometry(frames: Sequence) -> PairGeometry:
    """Distance, facing and label of every pair of people in annotated ``frames``.

    Raises
    ------
    ValueError
        If a frame has no annotation (its timestamp is named).
    """
    d, fc, tg, fr, pr = [], [], [], [], []
    for k, f in enumerate(as_frames(frames)):
        if not f.annotated:
            raise ValueError(f"frame {f.timestamp!r} has no annotated groups")
        if f.n_people < 2:
            continue
        i, j = np.triu_indices(f.n_people, 1)
        v = f.xy[j] - f.xy[i]
        bearing = np.arctan2(v[:, 1], v[:, 0])
        lab = f.group_labels()
        d.append(np.linalg.norm(v, axis=1))
        fc.append(0.5 * (np.cos(bearing - f.yaw[i]) + np.cos(bearing + np.pi - f.yaw[j])))
        tg.append((lab[i] == lab[j]) & (lab[i] >= 0))
        fr.append(np.full(len(i), k))
        pr.append(np.c_[i, j])
    if not d:
        e = np.zeros(0)
        return PairGeometry(e, e, e.astype(bool), e.astype(int), np.zeros((0, 2), dtype=int))
    return PairGeometry(np.concatenate(d), np.concatenate(fc), np.concatenate(tg),
                        np.concatenate(fr), np.concatenate(pr))


def together_rate(geometry: PairGeometry, edges, min_facing: float | None = None):
    """The share of pairs labelled together in each distance bin.

    Parameters
    ----------
    geometry : PairGeometry
    edges : sequence of float
        Bin edges in metres, increasing.
    min_facing : float, optional
        Only pairs facing each other at least this much (``facing >= min_facing``).

    Returns
    -------
    rate : ndarray (len(edges) - 1,)
        NaN for an empty bin.
    count : ndarray of int
        Pairs in each bin.
    """
    edges = np.asarray(edges, dtype=float)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError("edges must be at least two increasing numbers")
    keep = np.ones(len(geometry), dtype=bool) if min_facing is None else geometry.facing >= min_facing
    b = np.digitize(geometry.distance[keep], edges) - 1
    ok = (b >= 0) & (b < len(edges) - 1)
    count = np.bincount(b[ok], minlength=len(edges) - 1)
    yes = np.bincount(b[ok], weights=geometry.together[keep][ok].astype(float), minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(count > 0, yes / np.maximum(count, 1), np.nan)
    return rate, count


def disputed_pairs(mine: PairGeometry, theirs: PairGeometry, radius=(0.15, 0.15), min_neighbours: int = 20,
                   agreement: float = 0.8) -> np.ndarray:
    """Pairs of ``mine`` that the annotators of ``theirs`` would likely label the other way.

    For each pair of ``mine``, the pairs of ``theirs`` with nearly the same geometry
    (distance within ``radius[0]`` m and facing within ``radius[1]``) vote; a pair is
    disputed when at least ``min_neighbours`` vote and at least ``agreement`` of them
    carry the opposite label.

    Returns
    -------
    ndarray of int
        Indices into ``mine``, most one-sided vote first.
    """
    out = []
    for k in range(len(mine)):
        near = ((np.abs(theirs.distance - mine.distance[k]) <= radius[0])
                & (np.abs(theirs.facing - mine.facing[k]) <= radius[1]))
        n = int(near.sum())
        if n < min_neighbours:
            continue
        other = float(np.mean(theirs.together[near] != mine.together[k]))
        if other >= agreement:
            out.append((other, n, k))
    out.sort(key=lambda r: (-r[0], -r[1], r[2]))
    return np.array([k for _, _, k in out], dtype=int)
