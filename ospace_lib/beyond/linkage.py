"""Average linkage of pair probabilities: the pair detector's groups, and every cut at once.

Repeatedly merge the two clusters whose mean pairwise probability is highest (ties: the
first best pair in ``(a, b)`` order). The merge order does not depend on where the tree
is cut, so one run (:func:`linkage_path`) gives every cut (:func:`cut_path`);
:func:`average_link` is one cut, the run stopped as soon as no merge passes it.

Plain Python: frames hold a few dozen people at most, and numpy's per-call cost would
dominate.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linkage_path", "cut_path", "average_link"]


def linkage_path(n: int, prob, stop: float | None = None) -> list[tuple[float, int, int]]:
    """The merges of average linkage, in order.

    Parameters
    ----------
    n : int
    prob : array (n*(n-1)/2,)
        Pair probabilities in :func:`numpy.triu_indices` order.
    stop : float, optional
        End before the first merge whose mean probability is ``<= stop`` (no later merge
        can pass that cut); default: every merge.

    Returns
    -------
    list of (mean_probability, a, b)
        Cluster ``b`` merged into cluster ``a`` (clusters named by their first person).
    """
    prob = np.asarray(prob, dtype=float).reshape(-1)
    if len(prob) != n * (n - 1) // 2:
        raise ValueError(f"{n} people need {n * (n - 1) // 2} pair probabilities, got {len(prob)}")
    # S[a][b]: the sum of pair probabilities between clusters a and b
    S = [[0.0] * n for _ in range(n)]
    k = 0
    for a in range(n):
        for b in range(a + 1, n):
            S[a][b] = S[b][a] = float(prob[k])
            k += 1
    size = [1] * n
    alive = list(range(n))
    path = []
    while len(alive) > 1:
        best, pair = -np.inf, None
        for x, a in enumerate(alive):      # the first best pair in (a, b) order wins ties
            Sa, na = S[a], size[a]
            for b in alive[x + 1:]:
                v = Sa[b] / (na * size[b])
                if v > best:
                    best, pair = v, (a, b)
        if stop is not None and best <= stop:
            break
        a, b = pair
        path.append((best, a, b))
        for c in alive:
            S[a][c] += S[b][c]
        for c in alive:
            S[c][a] = S[a][c]
        S[a][a] = 0.0
        size[a] += size[b]
        alive.remove(b)
    return path


def cut_path(n: int, path, threshold: float) -> np.ndarray:
    """The labels of the merges of ``path`` whose mean probability exceeds ``threshold``:
    ``0..k-1`` in order of first appearance."""
    owner = list(range(n))
    for best, a, b in path:
        if best <= threshold:
            break
        owner = [a if o == b else o for o in owner]
    first = {}
    for o in owner:
        first.setdefault(o, len(first))
    return np.array([first[o] for o in owner], dtype=int)


def average_link(n: int, prob, threshold: float) -> np.ndarray:
    """Cluster ``n`` people by average linkage of pairwise probabilities.

    Repeatedly merges the two clusters whose mean pairwise probability is highest, while
    it exceeds ``threshold``.

    Parameters
    ----------
    n : int
    prob : array (n*(n-1)/2,)
        Pair probabilities in :func:`numpy.triu_indices` order.
    threshold : float

    Returns
    -------
    ndarray of int (n,)
        Cluster labels ``0..k-1`` in order of first appearance.
    """
    return cut_path(n, linkage_path(n, prob, stop=threshold), threshold)
