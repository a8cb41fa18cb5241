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

People out of reach of each other (farther apart than :data:`FRAME_REACH`, 6 m, through
everyone between them) are solved as separate frames, whatever ``split`` says: on one
frame the graph cut lets a person whose own o-space is occluded take any centre left,
however far, so a passer-by 20 m away could pull a member out of a group. Every
annotated frame of the datasets is one such group of people, so this changes none of
their partitions.

Neighbourhoods (``split=True``, the default with the expansion solver): a crowd is
solved neighbourhood by neighbourhood, with the same partition as the whole frame. The
bound: in any solve, person k can take label ``mu`` (or, as a member of a label that
moves wholly, join it) only if ``||c_k - mu||² < mdl + H_k``, ``c_k`` its proposal and
``H_k`` the cost it holds (a move must lower the energy, and the label cost ``mdl`` is
the most a whole label moving can save); and only people with ``||c_k - mu||² < mdl``
enter the visibility test of ``mu``. So if, in every solve, every label centre of a
group of people lies at least ``sqrt(mdl + H_k)`` from the proposal of every person k
outside it, each expansion move of the whole frame adds exactly 0 for the people
outside, visits the others' labels in the same order, and the solves of the groups
are those of the whole frame (a part that settles early stays settled: the same
centres give the same solve again). The first guess of the groups is the connected
components of "proposals closer than ``REACH_FACTOR * sqrt(mdl)``" (1.5: the
members of a label lie within about ``sqrt(mdl)`` of its centre, and ``sqrt(mdl + H)``
is about ``sqrt(mdl)`` again); the condition is then checked on the centres and held
costs the solves actually had (:func:`_certify`) and, where it fails, the two groups
are merged and solved again, at worst as the whole frame. Costs are computed only
between a label and the people of its group, with the same floating-point operations
in the same order as on the whole frame (the visibility sum included: numpy's pairwise
summation is reproduced, :func:`_pairwise_rows`), so not one bit of any cost changes.
The only assumption is the cap of :data:`_MAX_CYCLES` expansion cycles per solve,
counted per group instead of for the frame (convergence takes a handful). ``split=False``
runs the whole-frame code, the reference the tests hold the split to.

The expansion runs in C where ``ospace_lib._speedups`` is built (:mod:`ospace_lib._compiled`;
the same labels and held costs, bit for bit), else in the Python of :func:`_expand`.

Measured with :func:`ospace_lib.metrics.score_both` over all annotated frames
(published values in brackets): Cocktail Party F1 0.848 [0.848] / 0.640 [0.640], Coffee
Break Seq1 0.772 [0.770] / 0.452 [0.451], Seq2 0.944 [0.944] / 0.731 [0.731].
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np

from .._compiled import speedups
from ..validation import UnitsWarning, _stacklevel_outside_library, check_positions, frame_positions, naming_frame
from ..detection import Detection, Detector, as_frames, proposal_centres
from ..groups import labels_to_groups

__all__ = ["GCFF", "tune_gcff", "TUNE_STRIDES", "TUNE_MDLS", "labels_to_groups", "MAX_EXACT_LABELS", "SOLVERS"]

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
#: :meth:`GCFF.tune`'s grid: strides (m) and label costs (m²), spanning the published
#: settings (Coffee Break Seq2's 0.2 m / 0.7 m² to Cocktail Party's 0.7 m / 3.0 m²).
TUNE_STRIDES = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
TUNE_MDLS = (0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0)
#: Safety cap on expansion cycles per solve (convergence takes a handful).
_MAX_CYCLES = 1000
#: First guess of the neighbourhoods: people whose o-space proposals are closer than
#: ``REACH_FACTOR * sqrt(mdl)`` share one (see "Neighbourhoods" in the module docstring).
REACH_FACTOR = 1.5
#: Metres: people out of reach of each other (farther apart than this, through everyone
#: between them) are solved as separate frames. Within one frame the graph cut lets a
#: person whose own o-space is occluded take any centre that is left, however far: a
#: lone passer-by 20 m away could pull a member out of a group. Every annotated frame of
#: the four datasets is one such neighbourhood, so the published scores are unchanged.
FRAME_REACH = 6.0
#: Up to this many people every setting is solved on the whole frame, all settings in
#: one dense pass (:func:`_run_small`), without splitting or certifying (the same partitions: nothing is
#: split); larger frames are split into neighbourhoods first.
_SMALL_FRAME = 12
#: Most people one neighbourhood may hold: it is solved as one problem, whose memory grows
#: as its size squared (about 2 GB at 3,000 people standing together, 3 GB at 4,000). A
#: larger one is refused with a message instead of running the machine out of memory.
MAX_NEIGHBOURHOOD = 4000
#: Problems larger than this look for the people near a label among its candidates (see :func:`_expand`).
_SCAN_ALL = 24
#: Their candidates are the people costing less than ``h`` plus a bound on the current
#: costs: the largest current cost plus this many times (it + ``h``); found again when a
#: current cost passes the bound (any slack >= 0 gives the same labels; 1 rebuilds rarely).
_CANDIDATE_SLACK = 1.0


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


#: A stride (m) or label cost (m²) above these looks like centimetres: an o-space lies
#: within a metre or so of its members, and the published settings are 0.2-0.7 m and
#: 0.7-3 m².
CM_SUSPECT_STRIDE = 5.0
CM_SUSPECT_MDL = 100.0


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
    split : bool, default True
        Solve neighbourhood by neighbourhood (expansion only): the same partitions,
        with a cost that grows with the number of people instead of its cube (see
        "Neighbourhoods" in the module docstring). ``False``: the whole frame at once.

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

    def __init__(self, stride: float, mdl: float, max_iter: int = 10, *, solver: str = "expansion",
                 split: bool = True):
        self.stride = _positive_finite("stride", stride, allow_zero=True)
        self.mdl = _positive_finite("mdl", mdl)
        if self.stride > CM_SUSPECT_STRIDE or self.mdl > CM_SUSPECT_MDL:
            warnings.warn(f"GCFF(stride={self.stride:g}, mdl={self.mdl:g}) looks like centimetres: stride is in "
                          f"metres and mdl in square metres (Cocktail Party's: 0.7 and 3.0); divide by 100 and "
                          "10000", UnitsWarning, stacklevel=_stacklevel_outside_library())
        if isinstance(max_iter, bool) or not isinstance(max_iter, numbers.Integral) or max_iter < 1:
            raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
        self.max_iter = int(max_iter)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver
        self.split = bool(split)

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
        """Parameters of this detector (scikit-learn convention: ``sklearn.base.clone`` works)."""
        return {"stride": self.stride, "mdl": self.mdl, "max_iter": self.max_iter, "solver": self.solver,
                "split": self.split}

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
            # the deprecated batch call takes frames (a Dataset or a sequence of Frames); anything
            # else is the one-frame call with its orientations missing, and fails as the others' does
            if not (hasattr(xy, "frames") or (isinstance(xy, (list, tuple)) and xy
                                              and all(hasattr(f, "xy") for f in xy))):
                return super().predict(xy, yaw, T=T, room=room)   # fails with the contract's own error
            warnings.warn("GCFF.predict(frames) is deprecated: use GCFF.predict_frames(frames)",
                          DeprecationWarning, stacklevel=2)
            return self.predict_frames(xy)
        return super().predict(xy, yaw, T=T, room=room)

    def predict_frames(self, frames, *, T=None) -> list[list[tuple[int, ...]]]:
        """Each frame's groups as tuples of ids (two or more people), as
        :func:`~ospace_lib.groups.labels_to_groups` orders them."""
        self._resolve_T(T)
        out = []
        for f in as_frames(frames):
            with naming_frame(f):       # a crowd too large: which frame
                out.append(labels_to_groups(f.ids, self.partition(*frame_positions(f), validate=False)))
        return out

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
    # a new room

    def tune(self, frames, T="2/3", strides=None, mdls=None) -> "GCFF":
        """A new GCFF whose stride and mdl score best on annotated ``frames`` (this one is
        left unchanged): grid search over ``strides`` x ``mdls`` (default
        :data:`TUNE_STRIDES` x :data:`TUNE_MDLS`) by F1 at ``T``.

        Ties go to the setting nearest this detector's own, by the relative distance
        ``sqrt(((s - s0) / s0)² + ((m - m0) / m0)²)`` (``s0`` at least 0.1 m), then to the
        smaller stride, then the smaller mdl; ``GCFF(**FIXED_GCFF).tune(frames)`` breaks ties
        towards the one fixed setting. The new detector's ``tuning_`` holds
        ``{(stride, mdl): F1}``.

        Raises
        ------
        ValueError
            If no frame is given or one is not annotated.
        """
        from ..detection import t_key
        from ..metrics import f1_at

        frames = as_frames(frames)
        if not frames:
            raise ValueError("no frames to tune GCFF on")
        for f in frames:
            if getattr(f, "groups", None) is None:
                raise ValueError(f"frame {f.timestamp!r} has no annotated groups: GCFF.tune needs labelled frames")
        T = t_key(T)
        grid = [(float(st), float(m)) for st in (TUNE_STRIDES if strides is None else strides)
                for m in (TUNE_MDLS if mdls is None else mdls)]
        params = self.get_params()
        params.pop("stride"), params.pop("mdl"), params.pop("split")
        groups = {g: [] for g in grid}
        lockstep = self.solver == "expansion" and self.split
        for f in frames:
            xy, yaw = check_positions(f.xy, f.yaw)
            if lockstep and len(xy) >= 2:  # every setting solved together (the same partitions)
                labs = _split_segments(xy, yaw, grid, self.max_iter)
            else:
                labs = [type(self)(st, m, split=self.split, **params).partition(xy, yaw, validate=False)
                        for st, m in grid]
            for g, lab in zip(grid, labs):
                groups[g].append(labels_to_groups(f.ids, lab))
        truth = [f.groups for f in frames]
        scores = {g: f1_at(truth, groups[g], T) for g in grid}
        s0, m0 = max(self.stride, 0.1), self.mdl
        near = lambda g: ((g[0] - self.stride) / s0) ** 2 + ((g[1] - m0) / m0) ** 2
        best = max(grid, key=lambda g: (round(scores[g], 9), -near(g), -g[0], -g[1]))
        new = type(self)(best[0], best[1], split=self.split, **params)
        new.tuning_ = scores
        new.T = T                        # what it was tuned for, as adapt and calibrate say
        return new

    # ---------------------------------------------------------------------------------
    # internals (centimetres)

    def _segment(self, xy, yaw) -> np.ndarray:
        return _apart(xy, lambda idx: [self._segment_one(xy[idx], yaw[idx])])[0]

    def _segment_one(self, xy, yaw) -> np.ndarray:
        """:meth:`_segment` of people within reach of each other (:data:`FRAME_REACH`)."""
        P = len(xy)
        if P < 2:
            return np.zeros(P, dtype=np.int64)
        if self.solver == "exact" and P > MAX_EXACT_LABELS:
            raise ValueError(
                f"solver='exact' handles at most {MAX_EXACT_LABELS} people, got {P}; use solver='expansion'"
            )
        # a small frame is one problem: the whole-frame code below is then the fastest
        if self.split and self.solver == "expansion" and P > _SMALL_FRAME:
            return _split_segments(xy, yaw, [(self.stride, self.mdl)], self.max_iter)[0]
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
    """Assignment costs (P, L): squared distance plus visibility penalty, in cm / cm²
    (:func:`_dense_costs` of the one problem)."""
    return _dense_costs(prop[None, :, 0], prop[None, :, 1], pos[:, 0], pos[:, 1],
                        centres[None, :, 0], centres[None, :, 1], np.array([float(h)]))[0].T


def _solve_expansion(cost, h, init):
    """Alpha-expansion with label cost ``h`` and no pairwise terms, from labelling ``init``.

    Labels are visited in index order, cycle after cycle, until a cycle accepts no move.
    Each move is solved exactly, label by label (see the module docstring).
    """
    return np.asarray(_expand_costs(np.ascontiguousarray(cost.T), h, init)[0], dtype=np.int64)


def _expand_costs(cost, h, init):
    """:func:`_expand` of the costs ``cost`` (L, n), an array: in C where
    ``ospace_lib._speedups`` is built (the same labels and held costs, bit for bit), else
    in Python. Returns the labels (a list) and the held costs."""
    if speedups is not None:
        n = cost.shape[1]
        lab = np.empty(n, dtype=np.int64)
        held = np.empty(n)
        speedups.expand(np.ascontiguousarray(cost, dtype=float), float(h), np.asarray(init, dtype=np.int64),
                        lab, held, _MAX_CYCLES)
        return lab.tolist(), held
    return _expand(cost.tolist(), h, init)


def _candidates(block, limit) -> list:
    """For each row (label) of ``block`` (L, n), the people whose cost is below ``limit``."""
    rows, cols = np.nonzero(block < limit)
    ends = np.cumsum(np.bincount(rows, minlength=len(block))).tolist()
    cols = cols.tolist()
    return [cols[s:e] for s, e in zip([0] + ends[:-1], ends)]


def _expand(CT, h, init, block=None):
    """:func:`_solve_expansion` on ``CT[l][i]`` (person i's cost under label l, lists).

    Returns the labels and, for each person, the largest cost it held during the solve
    (its starting cost, or the cost of a label it moved to): what the neighbourhood
    certificate of :func:`_split_segments` needs.

    ``block`` (large problems): the same costs as an array (L, n), so that the people
    who may take part in a move (see below) are looked for only among each label's
    *candidates*, those whose cost under it is below ``h`` plus a bound on everyone's
    current cost (found in one numpy pass, found again whenever a current cost passes
    the bound), instead of among everyone.
    """
    L = len(CT)
    lab = [int(x) for x in init]
    n = len(lab)
    cur = [CT[l][i] for i, l in enumerate(lab)]  # each person's cost under its label
    held = list(cur)
    members = [[] for _ in range(L)]
    for i, l in enumerate(lab):
        members[l].append(i)
    tol = 1e-9 * h
    people = range(n)
    top = max(cur) if cur else 0.0  # never below anyone's current cost
    bound = -np.inf  # block: the candidates are found at the first label, and again when top passes it
    for _ in range(_MAX_CYCLES):
        moved = False
        for a in range(L):
            Ca = CT[a]
            total = 0.0 if members[a] else h
            switch = []
            # Only a label with a member for whom alpha costs less than h more can take
            # part: if every member's delta is >= h, the whole label moving costs >= 0
            # and no member gains alone, so it adds exactly 0 to the move. Skipping those
            # labels changes no number (the others are visited in the same order).
            if block is None:
                near = {lab[i] for i in people if Ca[i] - cur[i] < h}
            else:  # only people with Ca[i] < h + cur[i] <= h + top <= h + bound can
                if top > bound:
                    bound = top + _CANDIDATE_SLACK * (top + h)
                    cands = _candidates(block, (h + bound) * (1 + 1e-9))
                near = {lab[i] for i in cands[a] if Ca[i] - cur[i] < h}
            for l in sorted(near):
                mem = members[l]
                if l == a or not mem:
                    continue
                if len(mem) == 1:  # the same numbers as below, for a label of one person:
                    i = mem[0]  # all_in = delta - h, some_in = 0 (its only member stays)
                    dl = Ca[i] - cur[i] - h
                    if dl < 0:
                        total += dl
                        switch.append(i)
                    continue
                Cl = CT[l]
                deltas = [Ca[i] - Cl[i] for i in mem]
                all_in = sum(deltas) - h  # the whole label moves to alpha, its cost saved
                if min(deltas) >= 0:  # no member gains alone: all or nothing (some_in = 0)
                    if all_in < 0:
                        total += all_in
                        switch.extend(mem)
                    continue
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
                    cur[i] = Ca[i]
                    if Ca[i] > held[i]:
                        held[i] = Ca[i]
                    if Ca[i] > top:
                        top = Ca[i]
                members[a].extend(switch)
                members[a].sort()
                moved = True
        if not moved:
            break
    return lab, held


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


# --------------------------------------------------------------------------------------
# the neighbourhood split (exact; see the module docstring)


def _pairwise_rows(rows, pos, vals, n_rows, n):
    """Sums of rows of length ``n`` known only by their non-zero terms, added exactly as
    numpy's pairwise summation adds a whole row (``a.sum(axis=-1)`` of a C-contiguous
    array): term ``vals[t]`` sits in row ``rows[t]`` at position ``pos[t]``, sorted by
    (row, position). So a row's sum does not depend on which zeros it was given.

    Each step of the recursion works on the rows its terms fall in, not on all ``n_rows``:
    in a crowd of thousands, a frame-wide vector at every step made the cost quadratic."""
    out = np.zeros(n_rows)
    if len(rows):
        u, inv = np.unique(rows, return_inverse=True)
        out[u] = _pairwise_present(inv, pos, vals, len(u), n)
    return out


def _pairwise_present(rows, pos, vals, n_rows, n):
    """:func:`_pairwise_rows` for rows numbered 0 .. ``n_rows`` - 1, each with a term, so
    that a step's vectors are as long as its terms, never the frame's."""
    if n < 8:  # numpy: one accumulator, in order
        return np.bincount(rows, weights=vals, minlength=n_rows).astype(float, copy=False)
    if n <= 128:  # numpy: 8 accumulators over the multiple of 8, then the rest in order
        cut = n - n % 8
        main = pos < cut
        acc = np.bincount(rows[main] * 8 + pos[main] % 8, weights=vals[main],
                          minlength=n_rows * 8).astype(float, copy=False).reshape(n_rows, 8)
        res = ((acc[:, 0] + acc[:, 1]) + (acc[:, 2] + acc[:, 3])) + ((acc[:, 4] + acc[:, 5]) + (acc[:, 6] + acc[:, 7]))
        if cut < n:
            tail = ~main
            tr, tp, tv = rows[tail], pos[tail], vals[tail]
            for o in range(cut, n):
                m = tp == o
                if m.any():
                    res[tr[m]] += tv[m]
        return res
    n2 = n // 2
    n2 -= n2 % 8  # numpy: halves, the first a multiple of 8
    left = pos < n2
    right = ~left
    # each half over the rows of this step (a row without a term in a half adds an exact 0.0)
    return (_pairwise_rows(rows[left], pos[left], vals[left], n_rows, n2)
            + _pairwise_rows(rows[right], pos[right] - n2, vals[right], n_rows, n - n2))


def _flat_costs(PX, PY, QX, QY, CX, CY, e_row, e_person, e_set, h_e, n_frame):
    """:func:`_costs` of many independent problems at once, for the (label, person)
    entries listed (label row ``e_row``, person ``e_person`` of setting ``e_set``).

    Each entry's number is computed by the same floating-point operations, in the same
    order, as :func:`_costs` computes it on the whole frame of ``n_frame`` people, the
    sum over occluders included (:func:`_pairwise_rows`): splitting the frame changes
    no bit of any cost."""
    cx, cy = CX[e_row], CY[e_row]
    dx = PX[e_set, e_person] - cx
    dy = PY[e_set, e_person] - cy
    cost = dx * dx + dy * dy
    qx = QX[e_person] - cx
    qy = QY[e_person] - cy
    n = np.sqrt(qx * qx + qy * qy)
    ins = np.flatnonzero(cost < h_e)  # who takes part in the visibility test, by label row
    if len(ins) < 2:
        return cost
    g = e_row[ins]
    cnt = np.bincount(g)
    start = np.cumsum(cnt) - cnt
    ck = cnt[g]
    k_ent = np.repeat(ins, ck)
    base = np.repeat(start[g], ck)
    ramp = np.arange(len(k_ent)) - np.repeat(np.cumsum(ck) - ck, ck)
    j_ent = ins[base + ramp]
    keep = n[k_ent] > n[j_ent]  # k farther than j
    if not keep.any():
        return cost
    k_ent, j_ent = k_ent[keep], j_ent[keep]
    safe = np.where(n > 0, n, 1.0)
    ux, uy = qx / safe, qy / safe
    cos = ux[k_ent] * ux[j_ent] + uy[k_ent] * uy[j_ent]
    hid = cos > _VIS_COS
    if not hid.any():
        return cost
    k_ent, j_ent, cos = k_ent[hid], j_ent[hid], cos[hid]
    expo = np.minimum(cos * (n[k_ent] / safe[j_ent]), _VIS_MAX_EXPONENT)
    pen = _pairwise_rows(k_ent, e_person[j_ent], _VIS_BASE ** expo, len(cost), n_frame)
    return cost + pen


def _run_problems(problems, PX, PY, QX, QY, max_iter, n_frame):
    """GCFF's solves (:meth:`GCFF._segment`'s loop) for independent problems, in lockstep.

    ``problems``: ``(setting, members, h)``, members ascending. Returns, for each, the
    final labels of its members, the label centres used by each solve (stacked) and
    each member's largest held cost over the solves."""
    nq = len(problems)
    members = [np.asarray(m, dtype=np.int64) for _, m, _ in problems]
    sets = np.array([s for s, _, _ in problems], dtype=np.int64)
    hs = np.array([h for _, _, h in problems], dtype=float)
    seg = [list(range(len(m))) for m in members]
    centres = [np.column_stack([PX[s, m], PY[s, m]]) for s, m in zip(sets, members)]
    history = [[] for _ in range(nq)]
    held_max = [np.zeros(len(m)) for m in members]
    active = list(range(nq))
    for _ in range(max_iter):
        if not active:
            break
        Ls = np.array([len(centres[q]) for q in active])
        ns = np.array([len(members[q]) for q in active])
        row_off = np.cumsum(Ls) - Ls
        C = np.vstack([centres[q] for q in active])
        sizes = Ls * ns
        e_off = np.cumsum(sizes) - sizes
        e_q = np.repeat(np.arange(len(active)), sizes)
        t = np.arange(len(e_q)) - e_off[e_q]
        nq_e = ns[e_q]
        m_off = np.cumsum(ns) - ns
        mem_cat = np.concatenate([members[q] for q in active])
        e_row = row_off[e_q] + t // nq_e
        e_person = mem_cat[m_off[e_q] + t % nq_e]
        act = np.asarray(active)
        cost = _flat_costs(PX, PY, QX, QY, C[:, 0], C[:, 1], e_row, e_person, sets[act][e_q], hs[act][e_q],
                           n_frame)
        flat = cost.tolist()
        still = []
        new_lab = []
        for k, q in enumerate(active):
            L, n, o = int(Ls[k]), int(ns[k]), int(e_off[k])
            CT = [flat[o + l * n: o + (l + 1) * n] for l in range(L)]
            history[q].append(centres[q])
            block = cost[o: o + L * n].reshape(L, n) if n > _SCAN_ALL else None
            lab, held = _expand(CT, float(hs[q]), seg[q], block)
            np.maximum(held_max[q], held, out=held_max[q])
            remap = {u: r for r, u in enumerate(sorted(set(lab)))}
            new = [remap[u] for u in lab]
            changed = new != seg[q]
            seg[q] = new
            new_lab.append((q, new, len(remap)))
            if changed:
                still.append(q)
        # centres of the new labels: the mean of their members' proposals (as _segment)
        ks = np.array([k for _, _, k in new_lab])
        lab_off = np.cumsum(ks) - ks
        idx = np.concatenate([np.asarray(new, dtype=np.int64) + lab_off[r] for r, (_, new, _) in enumerate(new_lab)])
        w_set = np.concatenate([np.full(len(members[q]), sets[q]) for q, _, _ in new_lab])
        tot = int(ks.sum())
        wx = PX[w_set, mem_cat]
        wy = PY[w_set, mem_cat]
        cnt = np.bincount(idx, minlength=tot).astype(float)
        cen = np.stack([np.bincount(idx, weights=wx, minlength=tot),
                        np.bincount(idx, weights=wy, minlength=tot)], axis=1) / cnt[:, None]
        for r, (q, _, k) in enumerate(new_lab):
            centres[q] = cen[lab_off[r]: lab_off[r] + k]
        active = still
    return seg, [np.vstack(h) for h in history], held_max


def _run_problems_c(problems, PX, PY, QX, QY, max_iter, n_frame):
    """:func:`_run_problems` with every solve of a round in one call of the C expansion
    (``ospace_lib._speedups.expand_batch``), the labels, centres and held costs kept in
    flat arrays: the same numbers (each label's centre summed in its members' order)."""
    nq = len(problems)
    members = [np.asarray(m, dtype=np.int64) for _, m, _ in problems]
    sets = np.array([s for s, _, _ in problems], dtype=np.int64)
    hs = np.array([h for _, _, h in problems], dtype=float)
    n_of = np.array([len(m) for m in members], dtype=np.int64)
    m_off = np.cumsum(n_of) - n_of
    mem_all = np.concatenate(members)
    set_of = np.repeat(sets, n_of)  # each entry's setting
    seg = np.arange(len(mem_all), dtype=np.int64) - np.repeat(m_off, n_of)  # first solve: a label each
    held = np.zeros(len(mem_all))
    C = np.column_stack([PX[set_of, mem_all], PY[set_of, mem_all]])  # the active problems' centres, stacked
    L_of = n_of.copy()
    active = np.arange(nq)
    rounds = []
    for _ in range(max_iter):
        if not len(active):
            break
        Ls, ns, mo = L_of[active], n_of[active], m_off[active]
        row_off = np.cumsum(Ls) - Ls
        sizes = Ls * ns
        e_off = np.cumsum(sizes) - sizes
        e_q = np.repeat(np.arange(len(active)), sizes)
        t = np.arange(len(e_q)) - e_off[e_q]
        nq_e = ns[e_q]
        e_row = row_off[e_q] + t // nq_e
        e_person = mem_all[mo[e_q] + t % nq_e]
        cost = _flat_costs(PX, PY, QX, QY, C[:, 0], C[:, 1], e_row, e_person, sets[active][e_q],
                           hs[active][e_q], n_frame)
        rounds.append((active, row_off, Ls, C))
        ks = np.empty(len(active), dtype=np.int64)
        changed = np.empty(len(active), dtype=np.int64)
        speedups.expand_batch(np.ascontiguousarray(cost, dtype=float), e_off, Ls, ns, hs[active], mo, seg, held,
                              ks, changed, _MAX_CYCLES)
        keep = changed.astype(bool)
        active = active[keep]
        if not len(active):
            break
        # the new centres of the problems still moving: the mean of their labels' proposals
        kk, nk = ks[keep], n_of[active]
        lab_off = np.cumsum(kk) - kk
        pos = np.repeat(m_off[active] - (np.cumsum(nk) - nk), nk) + np.arange(int(nk.sum()))
        idx = seg[pos] + np.repeat(lab_off, nk)
        tot = int(kk.sum())
        cnt = np.bincount(idx, minlength=tot).astype(float)
        C = np.stack([np.bincount(idx, weights=PX[set_of[pos], mem_all[pos]], minlength=tot),
                      np.bincount(idx, weights=PY[set_of[pos], mem_all[pos]], minlength=tot)], axis=1) / cnt[:, None]
        L_of[active] = kk
    history = [[] for _ in range(nq)]
    for act, row_off, Ls, cen in rounds:
        for q, o, L in zip(act.tolist(), row_off.tolist(), Ls.tolist()):
            history[q].append(cen[o: o + L])
    return ([seg[o: o + n] for o, n in zip(m_off.tolist(), n_of.tolist())], [np.vstack(h) for h in history],
            [held[o: o + n] for o, n in zip(m_off.tolist(), n_of.tolist())])


def _dense_costs(PX, PY, QX, QY, CX, CY, h):
    """Assignment costs of several whole-frame problems at once (:func:`_costs` is the one
    problem): squared distance of a person's proposal to a label centre, plus the
    visibility penalty of the people between that person and the centre, in cm / cm².

    Problem ``a``'s proposals ``PX[a], PY[a]`` (P,), label centres ``CX[a], CY[a]`` (L,)
    (rows past a problem's own labels may be NaN: they cost NaN and hide no one), people
    at ``QX, QY`` (P,), label cost ``h[a]``. Returns (A, L, P). Each problem's numbers are
    the same bits as when it is computed alone (elementwise operations; the occluders
    summed along a contiguous row of length P)."""
    dx = PX[:, None, :] - CX[:, :, None]
    dy = PY[:, None, :] - CY[:, :, None]
    cost = dx * dx + dy * dy  # (A, L, P)
    qx = QX[None, None, :] - CX[:, :, None]
    qy = QY[None, None, :] - CY[:, :, None]
    n = np.sqrt(qx * qx + qy * qy)  # (A, L, P)
    inside = cost < h[:, None, None]
    pair = inside[..., :, None] & inside[..., None, :] & (n[..., :, None] > n[..., None, :])  # k farther than j
    if not pair.any():
        return cost
    safe = np.where(n > 0, n, 1.0)
    ux, uy = qx / safe, qy / safe
    cos = ux[..., :, None] * ux[..., None, :] + uy[..., :, None] * uy[..., None, :]  # (A, L, k, j)
    hidden = pair & (cos > _VIS_COS)
    if not hidden.any():
        return cost
    expo = np.where(hidden, cos * (n[..., :, None] / safe[..., None, :]), 0.0)
    expo = np.minimum(expo, _VIS_MAX_EXPONENT)
    pen = np.where(hidden, _VIS_BASE ** expo, 0.0).sum(axis=-1)
    return cost + pen


def _run_small(PX, PY, QX, QY, hs, max_iter):
    """GCFF's solves (:meth:`GCFF._segment`'s loop) of a few people for several settings
    at once, each on the whole frame: row ``a`` of ``PX, PY`` is setting ``a``'s proposals,
    ``hs[a]`` its label cost. One dense cost pass serves every setting still moving, and
    one weighted count moves all their centres (each label's sum in its members' order,
    as :meth:`GCFF._segment` adds them)."""
    S, P = PX.shape
    seg = [list(range(P)) for _ in range(S)]
    CX, CY = PX.copy(), PY.copy()  # (active, labels): each problem's centres, NaN past its own
    active = list(range(S))
    for _ in range(max_iter):
        if not active:
            break
        act = np.asarray(active)
        cost = _dense_costs(PX[act], PY[act], QX, QY, CX, CY, hs[act])
        still, labs, ks = [], [], []
        for r, a in enumerate(active):
            n_lab = len(set(seg[a]))
            lab = _expand_costs(cost[r, :n_lab], float(hs[a]), seg[a])[0]
            remap = {u: k for k, u in enumerate(sorted(set(lab)))}
            new = [remap[u] for u in lab]
            if new != seg[a]:
                still.append(r)
            seg[a] = new
            labs.append(new)
            ks.append(len(remap))
        if not still:
            break
        # the new centres of every problem still moving: the mean of its labels' proposals
        keep = np.asarray(still)
        L = max(ks[r] for r in still)
        idx = (np.asarray([labs[r] for r in still]) + (np.arange(len(keep)) * L)[:, None]).reshape(-1)
        tot = len(keep) * L
        cnt = np.bincount(idx, minlength=tot).astype(float)
        with np.errstate(invalid="ignore"):  # labels past a problem's own: 0 / 0, NaN as wanted
            CX = (np.bincount(idx, weights=PX[act[keep]].reshape(-1), minlength=tot) / cnt).reshape(len(keep), L)
            CY = (np.bincount(idx, weights=PY[act[keep]].reshape(-1), minlength=tot) / cnt).reshape(len(keep), L)
        active = [active[r] for r in still]
    return [np.asarray(x, dtype=np.int64) for x in seg]


def _apart(xy, solve, hood=None) -> list:
    """``solve(idx)`` (a list of label arrays, one a setting, for the people ``idx``) run on
    each group of people within reach of each other (:data:`FRAME_REACH`), the labels of
    each group after those of the groups before it; one call when the frame is one group.
    ``hood``: those groups' labels (:func:`~ospace_lib.neighbourhoods.neighbourhoods` at
    :data:`FRAME_REACH`), when the caller has them already."""
    from ..neighbourhoods import neighbourhoods

    P = len(xy)
    if hood is None:
        hood = neighbourhoods(xy, reach=FRAME_REACH)
    if P < 2 or hood.max() == 0:
        return solve(np.arange(P))
    parts = [(idx, solve(idx)) for idx in _members(hood)]
    out = []
    for s in range(len(parts[0][1])):
        lab, at = np.empty(P, dtype=np.int64), 0
        for idx, labs in parts:
            local = np.asarray(labs[s], dtype=np.int64)
            lab[idx] = local + at
            at += int(local.max()) + 1 if len(local) else 0
        out.append(lab)
    return out


def _split_segments(xy, yaw, settings, max_iter, reach_factor=None, hood=None):
    """GCFF's labels of one frame for each ``(stride, mdl)`` of ``settings``, neighbourhood
    by neighbourhood; the same partitions as :meth:`GCFF._segment` (people out of reach of
    each other, :data:`FRAME_REACH`, solved as separate frames, the rest as a whole).

    For each setting the frame is split into the connected components of "o-space
    proposals closer than ``reach_factor * sqrt(mdl)``"; the components are solved
    independently (in lockstep, one numpy pass for all), and a certificate then checks
    what makes the whole-frame computation identical: that no label centre of any
    solve of a component lies within ``sqrt(mdl + H_k)`` of the proposal of a person k
    of another component, ``H_k`` the largest cost k held in its own solves. Where the
    check fails the components are merged and solved again (at worst: the whole frame).
    ``hood``: the frame's neighbourhoods at :data:`FRAME_REACH`, when the caller has them.
    """
    return _apart(xy, lambda idx: _split_segments_one(xy[idx], yaw[idx], settings, max_iter, reach_factor)
                  if len(idx) >= 2 else [np.zeros(len(idx), dtype=np.int64) for _ in settings], hood)


def _split_segments_one(xy, yaw, settings, max_iter, reach_factor=None):
    """:func:`_split_segments` of people within reach of each other (:data:`FRAME_REACH`)."""
    from ..neighbourhoods import close_pairs, components

    reach_factor = REACH_FACTOR if reach_factor is None else reach_factor
    P = len(xy)
    pos = xy * _CM
    S = len(settings)
    head = np.column_stack([np.cos(yaw), np.sin(yaw)])
    PX = np.empty((S, P))
    PY = np.empty((S, P))
    hs = []
    comps = []
    for s, (stride, mdl) in enumerate(settings):
        prop = pos + (stride * _CM) * head
        PX[s], PY[s] = prop[:, 0], prop[:, 1]
        h = mdl * _CM**2
        hs.append(h)
        if P > _SMALL_FRAME:
            i, j, _ = close_pairs(prop, reach_factor * np.sqrt(h))
            comps.append(components(P, i, j))
    QX, QY = pos[:, 0].copy(), pos[:, 1].copy()
    if P <= _SMALL_FRAME:
        # a small frame: every setting solved on the whole frame (nothing split, nothing to
        # certify), all of them together: one dense cost pass (:func:`_run_small`)
        return _run_small(PX, PY, QX, QY, np.asarray(hs, dtype=float), max_iter)
    solved = [{} for _ in range(S)]  # members.tobytes() -> (labels, history, held)
    while True:
        groups = [_members(c) for c in comps]
        for s, g in enumerate(groups):
            _check_neighbourhood(max(len(m) for m in g), P, *settings[s], reach_factor)
        todo = [(s, m, hs[s]) for s in range(S) for m in groups[s] if len(m) >= 2 and m.tobytes() not in solved[s]]
        if todo:
            run = _run_problems if speedups is None else _run_problems_c
            seg, hist, held = run(todo, PX, PY, QX, QY, max_iter, P)
            for (s, m, _), a, b, c in zip(todo, seg, hist, held):
                solved[s][m.tobytes()] = (a, b, c)
        merged = False
        for s in range(S):
            if len(groups[s]) == 1:
                continue  # nothing split, nothing to certify
            new = _certify(s, comps[s], groups[s], solved[s], PX, PY, hs[s])
            if new is not None:
                comps[s] = new
                merged = True
        if not merged:
            break
    out = []
    for s in range(S):
        # each component's labels after those of the components before it (in order)
        local = [solved[s][m.tobytes()][0] if len(m) > 1 else [0] for m in groups[s]]
        ks = np.array([np.max(a) + 1 for a in local], dtype=np.int64)
        lab = np.empty(P, dtype=np.int64)
        lab[np.concatenate(groups[s])] = (np.concatenate([np.asarray(a, dtype=np.int64) for a in local])
                                          + np.repeat(np.cumsum(ks) - ks, [len(m) for m in groups[s]]))
        out.append(lab)
    return out


def _check_neighbourhood(n, P, stride, mdl, reach_factor) -> None:
    """Refuse a neighbourhood of more than :data:`MAX_NEIGHBOURHOOD` people (a ValueError)."""
    if n > MAX_NEIGHBOURHOOD:
        raise ValueError(
            f"{n} of the frame's {P} people stand in one neighbourhood (o-space proposals within "
            f"{reach_factor * np.sqrt(mdl):.1f} m of one another at stride {stride} m, mdl {mdl} m²); GCFF solves "
            f"it as one problem, whose memory grows as its size squared, so it takes at most "
            f"{MAX_NEIGHBOURHOOD}: give the frame in parts (areas of the floor)")


def _members(comp) -> list:
    """The people of each component of labels ``comp`` (0..C-1), ascending, as arrays."""
    order = np.argsort(comp, kind="stable")
    return np.split(order, np.cumsum(np.bincount(comp))[:-1])


def _certify(s, comp, groups, solved, PX, PY, h):
    """None when the split of setting ``s`` is certified exact (see :func:`_split_segments`),
    else the components with every offending pair merged. ``groups``: each component's
    people (:func:`_members`), every one of two or more solved in ``solved``."""
    from scipy.spatial import cKDTree

    P = len(comp)
    held = np.zeros(P)
    cx, cy, cc = [PX[s]], [PY[s]], [comp]  # everyone's own label centre (the first solve; singletons always)
    for c, m in enumerate(groups):
        if len(m) < 2:
            continue
        _, hist, hmax = solved[m.tobytes()]
        held[m] = hmax
        cx.append(hist[:, 0])
        cy.append(hist[:, 1])
        cc.append(np.full(len(hist), c))
    cx, cy, cc = np.concatenate(cx), np.concatenate(cy), np.concatenate(cc)
    r2 = (h + held.max()) * (1 + 1e-6)
    if P * len(cx) <= 40000:  # every (centre, person): cheaper than a tree for small frames
        dx = PX[s][None, :] - cx[:, None]
        dy = PY[s][None, :] - cy[:, None]
        ci, pk = np.nonzero(dx * dx + dy * dy < r2)
    else:
        # the label centres near each person's proposal, within that person's own radius: one
        # radius for all, the largest held cost's, took in the whole crowd when anyone held much
        prop = np.column_stack([PX[s], PY[s]])
        radius = np.sqrt((h + held) * (1 + 1e-6)) + 1e-6
        hits = cKDTree(np.column_stack([cx, cy])).query_ball_point(prop, radius, return_sorted=False)
        lens = np.fromiter((len(x) for x in hits), dtype=np.int64, count=len(hits))
        pk = np.repeat(np.arange(len(hits)), lens)
        ci = np.fromiter((c for x in hits for c in x), dtype=np.int64, count=int(lens.sum()))
    other = comp[pk] != cc[ci]
    ci, pk = ci[other], pk[other]
    dx = PX[s, pk] - cx[ci]
    dy = PY[s, pk] - cy[ci]
    bad = dx * dx + dy * dy < (h + held[pk]) * (1 + 1e-9)
    if not bad.any():
        return None
    return _merge(comp, cc[ci[bad]], comp[pk[bad]])


def _merge(comp, a, b):
    """Components ``comp`` with component pairs ``(a[k], b[k])`` joined."""
    from ..neighbourhoods import _first_appearance, components

    joined = components(int(comp.max()) + 1, a, b)
    return _first_appearance(joined[comp])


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
