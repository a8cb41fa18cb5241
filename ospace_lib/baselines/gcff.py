"""GCFF: graph-cuts f-formation detection (Setti et al., PLoS ONE 2015).

Each person votes for an o-space centre one ``stride`` in front of them; people are
assigned to candidate centres by minimising

    sum_i cost(i, label_i)  +  mdl * (number of labels used)

where ``cost(i, mu)`` is the squared distance from person i's proposed centre to the
label's centre ``mu`` plus a visibility penalty. Each used label's centre is then moved
to the mean of its members' proposals and the assignment is solved again, until the
labelling stops changing (at most ``max_iter`` solves). People who share a label form
a group.

Details, as the reference code behaves (each choice below was settled by reproducing
the published scores; see ``tests/test_gcff.py``):

* **Units.** The reference works in centimetres, and the visibility penalty ``100**x`` is
  a constant in cm². The public API takes metres and m²; internally positions and
  ``stride`` are multiplied by 100 and ``mdl`` by 1e4, so results are those of the
  reference whatever the input unit.
* **Visibility.** For a label centre ``mu``, only people whose squared distance
  ``||c_i - mu||²`` (before any penalty) is below ``mdl`` take part, both as occluders
  and as occluded. With ``d = position - mu`` for each of them, person k is hidden behind
  person j when ``|d_k| > |d_j|`` and ``cos(d_k, d_j) > 0.75``; k then pays
  ``100 ** (cos(d_k, d_j) * |d_k| / |d_j|)`` (the exponent is the product of the cosine
  and the distance ratio). Penalties from several occluders add up. (Summing and taking
  the maximum give identical groups on every annotated frame of the three GCFF
  datasets; filtering on all people instead of those below ``mdl`` changes one Cocktail
  Party frame, and ``100**cos * ratio`` changes many, both away from the published
  numbers.)
* **Optimisation** (``solver="expansion"``, the default). Alpha-expansion with label
  costs and no pairwise terms, visiting the labels in index order, cycle after cycle,
  until a whole cycle changes nothing; it starts from the current labelling (first solve:
  every person on their own label). Each expansion move is solved exactly: with no
  pairwise terms the move decomposes over the current labels (a label either moves
  wholly to ``alpha`` and saves its cost, or keeps at least one member, each other member
  moving when that lowers its own cost), which is what the graph cut of Delong et al.
  computes. This local optimum, not the global one, is what reproduces the published
  numbers, and it needs the full 10 solves (some frames alternate between two
  labellings; the reference stops on the 10th).
* ``solver="exact"`` returns the global minimum of each assignment problem (an
  uncapacitated facility location) by enumerating subsets of open labels, vectorised;
  it is offered for comparison, handles up to :data:`MAX_EXACT_LABELS` labels, and does
  *not* reproduce the published scores (Cocktail Party F1 0.855 / 0.646 instead of
  0.848 / 0.640; Coffee Break Seq1 0.768 / 0.471 instead of 0.770 / 0.451).

Measured with :func:`ospace_lib.metrics.score_both` over all annotated frames
(published values in brackets): Cocktail Party F1 0.848 [0.848] / 0.640 [0.640], Coffee
Break Seq1 0.772 [0.770] / 0.452 [0.451], Seq2 0.944 [0.944] / 0.731 [0.731].
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np

from ..validation import check_positions
from ..detection import Detection, Detector, as_frames, proposal_centres
from ..groups import labels_to_groups

__all__ = ["GCFF", "tune_gcff", "labels_to_groups", "MAX_EXACT_LABELS", "SOLVERS"]

#: Units of the reference implementation: centimetres per metre.
_CM = 100.0
#: Visibility: cosine above which a farther person counts as hidden behind a nearer one.
_VIS_COS = 0.75
#: Visibility: base of the penalty, a constant in cm².
_VIS_BASE = 100.0
#: Cap on the penalty's exponent, so that costs stay finite (100**150 = 1e300 cm²,
#: far above any cost that could still be chosen).
_VIS_MAX_EXPONENT = 150.0
#: Largest number of labels the exact solver enumerates (2**24 subsets).
MAX_EXACT_LABELS = 24
#: Accepted values of ``GCFF(solver=...)``.
SOLVERS = ("expansion", "exact")
#: Safety cap on expansion cycles per solve (convergence takes a handful).
_MAX_CYCLES = 1000


# --------------------------------------------------------------------------------------
# helpers


def _positive_finite(name, v, allow_zero=False):
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {v!r}")
    v = float(v)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be finite and {'>= 0' if allow_zero else '> 0'}, got {v!r}")
    return v


# --------------------------------------------------------------------------------------
# the model


class GCFF(Detector):
    """Graph-cuts f-formation detector (Setti et al. 2015), a faithful port.

    Parameters
    ----------
    stride : float
        Distance in metres from a person to the o-space centre they propose
        (Cocktail Party: 0.7).
    mdl : float
        Cost of each group (minimum description length), in square metres: a group is
        opened when it saves more than this in squared distances (Cocktail Party: 3.0).
    max_iter : int, default 10
        Largest number of assignment solves (each followed by moving the centres).
        The reference uses 10.
    solver : {"expansion", "exact"}, default "expansion"
        ``"expansion"``: alpha-expansion with label costs, as the reference; fast for
        any number of people, reproduces the published numbers. ``"exact"``: global
        minimum of each solve by enumeration (at most :data:`MAX_EXACT_LABELS` labels,
        that is people); for comparison only.

    Notes
    -----
    Everything is computed in centimetres internally (see the module docstring): the
    visibility penalty is a constant in cm², so this keeps the reference's behaviour.

    Examples
    --------
    >>> import numpy as np
    >>> model = GCFF(stride=0.7, mdl=3.0)
    >>> xy = np.array([[0.0, 0.0], [1.2, 0.0], [10.0, 0.0], [11.2, 0.0]])
    >>> yaw = np.array([0.0, np.pi, 0.0, np.pi])
    >>> model.predict(xy, yaw).groups
    [[0, 1], [2, 3]]
    """

    def __init__(self, stride: float, mdl: float, max_iter: int = 10, *, solver: str = "expansion"):
        self.stride = _positive_finite("stride", stride, allow_zero=True)
        self.mdl = _positive_finite("mdl", mdl)
        if isinstance(max_iter, bool) or not isinstance(max_iter, numbers.Integral) or max_iter < 1:
            raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
        self.max_iter = int(max_iter)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver

    @classmethod
    def for_dataset(cls, dataset, **kwargs) -> "GCFF":
        """The detector with a dataset's published parameters.

        Parameters
        ----------
        dataset : Dataset
            Must carry ``stride`` (m) and ``mdl`` (m²), as the GCFF ``.mat`` datasets do
            (read from ``settings_gc.mat``).
        **kwargs
            Passed on to :class:`GCFF` (``max_iter``, ``solver``).

        Raises
        ------
        ValueError
            If the dataset has no published GCFF parameters (for example SALSA).
        """
        name = getattr(dataset, "name", repr(dataset))
        stride = getattr(dataset, "stride", None)
        mdl = getattr(dataset, "mdl", None)
        if stride is None or mdl is None:
            raise ValueError(
                f"dataset {name!r} has no published GCFF parameters (stride/mdl from settings_gc.mat); "
                f"construct GCFF(stride=..., mdl=...) yourself"
            )
        return cls(stride=stride, mdl=mdl, **kwargs)

    def get_params(self, deep: bool = True) -> dict:
        """Parameters of this detector (scikit-learn convention)."""
        return {"stride": self.stride, "mdl": self.mdl, "max_iter": self.max_iter, "solver": self.solver}

    def __repr__(self):
        extra = "" if self.solver == "expansion" else f", solver={self.solver!r}"
        return f"GCFF(stride={self.stride!r}, mdl={self.mdl!r}, max_iter={self.max_iter}{extra})"

    # ---------------------------------------------------------------------------------
    # prediction

    def partition(self, xy, yaw, *, validate: bool = True) -> np.ndarray:
        """Partition labels of one frame: every person a label, people alone included.

        Parameters
        ----------
        xy : array-like of float, shape (P, 2)
            Positions in metres.
        yaw : array-like of float, shape (P,)
            Orientations in radians.
        validate : bool, default True
            Check shapes and finiteness first; ``False`` only for float arrays (P, 2) and
            (P,) already checked (a caller running many settings on one frame).

        Returns
        -------
        ndarray of int, shape (P,)
            Labels ``0..k-1`` numbered in order of first appearance; people with the
            same label form a group (a label held by one person is a singleton). The
            contract's labels (``-1`` alone) are :meth:`predict`'s.

        Raises
        ------
        ValueError
            If the shapes disagree or a value is not finite, or (``solver="exact"``)
            there are more than :data:`MAX_EXACT_LABELS` people.
        """
        if validate:
            xy, yaw = check_positions(xy, yaw)
        seg = self._segment(xy, yaw).tolist()
        # renumber in order of first appearance
        first = {}
        for label in seg:
            first.setdefault(label, len(first))
        return np.array([first[label] for label in seg], dtype=np.int64)

    def _detect(self, xy, yaw, T, room=None) -> Detection:
        # one setting serves both T: GCFF has nothing tuned per threshold
        return Detection.from_partition(self.partition(xy, yaw, validate=False),
                                        proposal_centres(xy, yaw, self.stride))

    def predict(self, xy, yaw=None, *, T=None, room=None) -> Detection:
        """Groups in one frame (see :meth:`ospace_lib.detection.Detector.predict`); each
        group's centre is the mean of its members' proposals, ``stride`` in front of them.

        ``predict(frames)`` with one argument is the batch call of earlier releases:
        deprecated, use :meth:`predict_frames`.
        """
        if yaw is None:
            warnings.warn("GCFF.predict(frames) is deprecated: use GCFF.predict_frames(frames)",
                          DeprecationWarning, stacklevel=2)
            return self.predict_frames(xy)
        return super().predict(xy, yaw, T=T, room=room)

    def predict_frames(self, frames, *, T=None) -> list[list[tuple[int, ...]]]:
        """Each frame's groups as tuples of ids (two or more people), as
        :func:`~ospace_lib.groups.labels_to_groups` orders them."""
        self._resolve_T(T)
        return [labels_to_groups(f.ids, self.partition(f.xy, f.yaw)) for f in as_frames(frames)]

    def predict_frame(self, xy, yaw, *, validate: bool = True) -> np.ndarray:
        """Deprecated name of :meth:`partition`."""
        warnings.warn("GCFF.predict_frame is deprecated: use GCFF.partition (or predict for a Detection)",
                      DeprecationWarning, stacklevel=2)
        return self.partition(xy, yaw, validate=validate)

    def predict_groups(self, frame) -> list[tuple[int, ...]]:
        """Deprecated: ``predict_frames([frame])[0]``."""
        warnings.warn("GCFF.predict_groups is deprecated: use GCFF.predict_frames([frame])[0]",
                      DeprecationWarning, stacklevel=2)
        return self.predict_frames([frame])[0]

    # ---------------------------------------------------------------------------------
    # internals (centimetres)

    def _segment(self, xy, yaw) -> np.ndarray:
        P = len(xy)
        if P == 0:
            return np.zeros(0, dtype=np.int64)
        if P == 1:
            return np.zeros(1, dtype=np.int64)
        if self.solver == "exact" and P > MAX_EXACT_LABELS:
            raise ValueError(
                f"solver='exact' handles at most {MAX_EXACT_LABELS} people, got {P}; use solver='expansion'"
            )
        pos = xy * _CM
        stride = self.stride * _CM
        h = self.mdl * _CM**2
        prop = pos + stride * np.column_stack([np.cos(yaw), np.sin(yaw)])
        seg = list(range(P))
        centres = prop
        for _ in range(self.max_iter):
            cost = _costs(prop, pos, centres, h)
            if self.solver == "exact":
                lab = _solve_exact(cost, h).tolist()
            else:
                lab = _solve_expansion(cost, h, seg).tolist()
            # relabel 0..k-1 in order of the old label numbers (the people are few: plain Python)
            remap = {u: k for k, u in enumerate(sorted(set(lab)))}
            new = [remap[u] for u in lab]
            changed = new != seg
            seg = new
            k = len(remap)
            idx = np.asarray(seg)
            centres = (np.stack([np.bincount(idx, weights=prop[:, 0], minlength=k),
                                 np.bincount(idx, weights=prop[:, 1], minlength=k)], axis=1)
                       / np.bincount(idx, minlength=k).astype(float)[:, None])
            if not changed:
                break
        return np.asarray(seg, dtype=np.int64)


def _costs(prop, pos, centres, h):
    """Assignment costs (P, L): squared distance plus visibility penalty, in cm / cm²."""
    diff = prop[:, None, :] - centres[None, :, :]
    cost = np.einsum("plk,plk->pl", diff, diff)  # (P, L)
    d = pos[None, :, :] - centres[:, None, :]  # (L, P, 2) person positions seen from each centre
    n = np.sqrt(np.einsum("lpk,lpk->lp", d, d))  # (L, P)
    inside = (cost < h).T  # (L, P): who takes part in the visibility test
    pair = inside[:, :, None] & inside[:, None, :] & (n[:, :, None] > n[:, None, :])  # k farther than j
    if not pair.any():
        return cost
    safe = np.where(n > 0, n, 1.0)  # n = 0 only where d is the zero vector, so u is 0 there
    u = d / safe[..., None]
    cos = np.einsum("lpk,lqk->lpq", u, u)  # (L, k, j)
    hidden = pair & (cos > _VIS_COS)  # n_j > 0 here, since cos of a zero vector is 0
    if not hidden.any():
        return cost
    expo = np.where(hidden, cos * (n[:, :, None] / safe[:, None, :]), 0.0)
    expo = np.minimum(expo, _VIS_MAX_EXPONENT)
    pen = np.where(hidden, _VIS_BASE ** expo, 0.0).sum(axis=2)  # (L, P): sum over occluders j
    return cost + pen.T


def _solve_expansion(cost, h, init):
    """Alpha-expansion with label cost ``h`` and no pairwise terms, from labelling ``init``.

    Labels are visited in index order, cycle after cycle, until a cycle accepts no move.
    Each move is solved exactly, label by label (see the module docstring).
    """
    P, L = cost.shape
    CT = cost.T.tolist()  # CT[l][i]: person i's cost under label l
    lab = [int(x) for x in init]
    members = [[] for _ in range(L)]
    for i, l in enumerate(lab):
        members[l].append(i)
    tol = 1e-9 * h
    for _ in range(_MAX_CYCLES):
        moved = False
        for a in range(L):
            Ca = CT[a]
            total = 0.0 if members[a] else h
            switch = []
            for l in range(L):
                mem = members[l]
                if l == a or not mem:
                    continue
                Cl = CT[l]
                deltas = [Ca[i] - Cl[i] for i in mem]
                all_in = sum(deltas) - h  # the whole label moves to alpha, its cost saved
                neg = [i for i, dl in zip(mem, deltas) if dl < 0]
                some_in = sum([dl for dl in deltas if dl < 0])
                if len(neg) == len(mem):  # at least one member must stay: the one losing least
                    k = max(range(len(mem)), key=lambda t: deltas[t])
                    some_in -= deltas[k]
                    neg = [i for t, i in enumerate(mem) if t != k]
                if all_in < some_in:
                    total += all_in
                    switch.extend(mem)
                else:
                    total += some_in
                    switch.extend(neg)
            if switch and total < -tol:
                for i in switch:
                    members[lab[i]].remove(i)
                    lab[i] = a
                members[a].extend(switch)
                members[a].sort()
                moved = True
        if not moved:
            break
    return np.asarray(lab, dtype=np.int64)


def _solve_exact(cost, h):
    """Global minimum of sum_i min_{l in S} cost[i, l] + h |S| over non-empty label sets S.

    Enumerates all subsets: the low labels' subsets as one array built by doubling,
    the high labels' subsets one at a time. Ties go to the first subset enumerated.
    """
    P, L = cost.shape
    lo = min(L, 14)

    def table(cols):
        m = np.full((1, P), np.inf)
        pc = np.zeros(1, dtype=np.int64)
        for l in cols:
            m = np.concatenate([m, np.minimum(m, cost[:, l])])
            pc = np.concatenate([pc, pc + 1])
        return m, pc

    m_lo, pc_lo = table(range(lo))
    m_hi, pc_hi = table(range(lo, L))
    best_e, best = np.inf, None
    for s_hi in range(len(m_hi)):
        e = np.minimum(m_lo, m_hi[s_hi]).sum(axis=1) + h * (pc_lo + pc_hi[s_hi])
        s_lo = int(np.argmin(e))
        if e[s_lo] < best_e:
            best_e, best = e[s_lo], (s_lo, s_hi)
    s = best[0] | (best[1] << lo)
    open_ = np.array([l for l in range(L) if s >> l & 1])
    return open_[np.argmin(cost[:, open_], axis=1)]


def tune_gcff(frames, strides=(0.4, 0.5, 0.6, 0.7, 0.8), mdls=(1.0, 2.0, 3.0, 4.0, 6.0, 8.0), T="2/3"):
    """GCFF's stride (m) and mdl (m²) chosen by F1 at ``T`` on annotated (training) frames.

    For datasets without published parameters (SALSA). Returns ``(GCFF, {(stride, mdl): F1})``.
    """
    from ..metrics import f1_at

    frames = list(frames)
    if not frames:
        raise ValueError("no frames to tune GCFF on")
    truth = [f.groups for f in frames]
    scores = {}
    for s in strides:
        for m in mdls:
            scores[(float(s), float(m))] = f1_at(truth, GCFF(stride=s, mdl=m).predict_frames(frames), T)
    best = max(scores, key=lambda k: (scores[k], -k[0], -k[1]))
    return GCFF(stride=best[0], mdl=best[1]), scores
