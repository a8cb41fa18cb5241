"""Groups from per-person labels, shared by every detector."""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["labels_to_groups", "repeated_members"]


def labels_to_groups(ids, labels, min_size: int = 2) -> list[tuple[int, ...]]:
    """Groups of people who share a label.

    Parameters
    ----------
    ids : array-like of int, shape (P,)
        Person ids.
    labels : array-like of int, shape (P,)
        One label per person; equal labels mean the same group, and a negative label
        means the person stands alone (as the o-space decoder marks them).
    min_size : int, default 2
        Smallest group kept (2 drops singletons, 1 keeps everyone).

    Returns
    -------
    list of tuple of int
        Each group's ids in ascending order; groups ordered by their smallest id.

    Raises
    ------
    ValueError
        If ``ids`` and ``labels`` are not 1-D of the same length, an id repeats, or
        ``min_size`` is not a positive integer.

    Examples
    --------
    >>> labels_to_groups([7, 3, 5, 9], [1, 0, 1, 2])
    [(5, 7)]
    """
    if isinstance(min_size, bool) or not isinstance(min_size, numbers.Integral) or min_size < 1:
        raise ValueError(f"min_size must be a positive integer, got {min_size!r}")
    ids = np.asarray(ids)
    labels = np.asarray(labels)
    if ids.ndim != 1 or labels.ndim != 1 or len(ids) != len(labels):
        raise ValueError(f"ids and labels must be 1-D of the same length, got shapes {ids.shape} and {labels.shape}")
    if len(ids) == 0:
        return []
    if not (np.issubdtype(ids.dtype, np.integer) or np.all(np.asarray(ids, float) == np.round(np.asarray(ids, float)))):
        raise ValueError("ids must be integers")
    ids = ids.astype(np.int64)
    if len(np.unique(ids)) != len(ids):
        raise ValueError("ids must be unique")
    out = []
    for lab in np.unique(labels[labels >= 0]):
        members = np.sort(ids[labels == lab])
        if len(members) >= min_size:
            out.append(tuple(int(m) for m in members))
    out.sort()
    return out


def repeated_members(groups) -> list[int]:
    """The people that ``groups`` list more than once, twice in one group or in two groups,
    sorted (empty when each person is in one group at most)."""
    seen, twice = set(), set()
    for g in groups:
        for m in g:
            (twice if m in seen else seen).add(m)
    return sorted(twice)
