"""A new room: adapt the pair detector from a few labelled frames, or calibrate it from unlabelled ones.

Trained on some rooms, :class:`~ospace_lib.beyond.affinity.AffinityDetector`'s pair
probabilities rank the pairs of a new room well, but where to cut them (the
average-linkage threshold) is learned from the training datasets' conventions: each
dataset draws its own line for "is this person in the group". Two remedies, both
returning a *new* detector (the one they start from never changes):

* :func:`calibrate` (``det.calibrate(frames)``) needs no labels. For each cut of the
  threshold grid it asks how well the detector's groups agree with GCFF's over the grid
  of GCFF settings the pair features already hold (:data:`~ospace_lib.beyond.affinity.GCFF_GRID`;
  agreement is the protocol's F1 at T with GCFF's groups in the place of the truth), takes
  the best-agreeing setting for each cut, and keeps the cut that agrees best. GCFF's grid
  spans the plausible o-space scales; the setting that the affinities agree with
  best pins down the room's scale and its line. A pure function of the unlabelled
  frames (:func:`label_free_thresholds`).
* :func:`adapt` (``det.adapt(frames)``) uses annotated frames of the new room. First a
  per-room calibration of the pair probabilities: a logistic model
  ``logit p' = a + b logit p + sum_g w_g c_g`` (``c_g`` the co-membership of the pair in
  GCFF setting ``g``: re-weighting the GCFF features for the room), fitted on the labelled
  pairs with a ridge penalty pulling ``(a, b, w)`` towards ``(0, 1, 0)``, the detector
  unchanged, so a handful of frames moves it only as far as they can tell. Then each T's
  cut is chosen by F1 on the labelled frames, ties going to the label-free cut of those
  same frames. The penalty is the first of :data:`ADAPT_RIDGES` (no calibration last)
  whose cuts score best on the labelled frames (both T's best F1 summed; ties to the
  stronger): the frames are fitted by log loss but judged by the protocol's F1, so where
  a few frames separate the pairs too well (a near-step calibration that no cut of the
  tree can use) they say so themselves.

Both are deterministic and cheap: the trees are not refitted, and the cut sweep runs
average linkage once a frame (:func:`linkage_path`) and cuts it at every threshold.
"""

from __future__ import annotations

import copy

import numpy as np

from ..detection import T_KEYS, as_frames, t_key
from ..groups import labels_to_groups
from ..metrics import score_both
from .linkage import cut_path, linkage_path

__all__ = ["ADAPT_RIDGE", "ADAPT_RIDGES", "linkage_path", "cut_path", "sweep_cuts", "gcff_partitions", "label_free_thresholds",
           "fit_calibration", "apply_calibration", "fit_rung", "calibrate", "frame_agreement", "OnlineCalibration",
           "adapt"]

#: Ridge penalty of the per-room calibration (in units of the labelled pairs' summed log
#: loss): about the weight of thirty pairs, so five frames of six people (75 pairs) move it
#: a little and twenty frames of a crowd (thousands of pairs) move it as the data say.
ADAPT_RIDGE = 30.0
#: The penalties :func:`adapt` chooses from, weakest first (``inf``: no calibration).
ADAPT_RIDGES = (ADAPT_RIDGE, 10 * ADAPT_RIDGE, float("inf"))
#: Logits are clipped to this magnitude before calibration (probabilities 1e-6 from 0 or 1).
_LOGIT_CLIP = 12.0


# ----------------------------------------------------------------------------- the cut sweep

def sweep_cuts(frames, probabilities, thresholds) -> dict:
    """``{threshold: each frame's groups (tuples of ids)}``, average linkage run once a frame."""
    paths = [linkage_path(f.n_people, p) for f, p in zip(frames, probabilities)]
    return {float(t): [labels_to_groups(f.ids, cut_path(f.n_people, pa, t)) for f, pa in zip(frames, paths)]
            for t in thresholds}


# ----------------------------------------------------------------------------- label-free cut

def gcff_partitions(n: int, X, n_gcff: int) -> list[np.ndarray]:
    """GCFF's partition of a frame of ``n`` people for each setting of the features'
    grid, read back from the co-membership columns (the last ``n_gcff`` of ``X``, pairs in
    ``numpy.triu_indices`` order): people together in a setting share a label."""
    from ..neighbourhoods import components

    X = np.asarray(X, dtype=float)
    i, j = np.triu_indices(n, 1)
    out = []
    for c in range(X.shape[1] - n_gcff, X.shape[1]):
        m = X[:, c] > 0.5
        out.append(components(n, i[m], j[m]))
    return out


def frame_agreement(detected, reference) -> np.ndarray:
    """Precision and recall of partitions of one frame against others, at each T.

    ``detected`` (D partitions) and ``reference`` (R partitions) are label arrays over the
    same people. Entry ``[d, r, t]`` is ``(precision, recall)`` of
    :func:`~ospace_lib.metrics.match_frame` with ``reference[r]``'s groups as the truth and
    ``detected[d]``'s as the detection, at ``T_KEYS[t]`` (singletons ignored; 1 where a side
    has no group), computed from the overlap counts at once instead of group by group.

    Returns
    -------
    ndarray, shape (D, R, len(T_KEYS), 2)
    """
    from fractions import Fraction

    def relabel(parts):
        parts = [np.unique(np.asarray(x), return_inverse=True)[1].reshape(-1) for x in parts]
        return np.array(parts, dtype=np.int64).reshape(len(parts), -1)

    A, B = relabel(detected), relabel(reference)
    D, R, P = len(A), len(B), A.shape[1]
    out = np.ones((D, R, len(T_KEYS), 2))
    if P == 0 or D == 0 or R == 0:
        return out
    # group sizes, and the overlap of every detected group with every reference group,
    # for all D x R pairs of partitions at once
    sa = np.bincount((np.arange(D)[:, None] * P + A).ravel(), minlength=D * P).reshape(D, P)
    sb = np.bincount((np.arange(R)[:, None] * P + B).ravel(), minlength=R * P).reshape(R, P)
    d, r = np.meshgrid(np.arange(D), np.arange(R), indexing="ij")
    key = ((d[..., None] * R + r[..., None]) * P + A[:, None, :]) * P + B[None, :, :]
    key, inter = np.unique(key.ravel(), return_counts=True)
    j, rest = key % P, key // P
    i, rest = rest % P, rest // P
    pr, pd = rest % R, rest // R
    ga, gb = sa[pd, i], sb[pr, j]
    both = (ga >= 2) & (gb >= 2)
    big = np.maximum(ga, gb)
    n_det = (sa >= 2).sum(axis=1)[:, None]     # (D, 1)
    n_true = (sb >= 2).sum(axis=1)[None, :]    # (1, R)
    for t, key_T in enumerate(T_KEYS):
        T = Fraction(key_T)
        # overlap / larger size >= T, in integers; with T > 1/2 each such pair is a
        # one-to-one match, as match_frame finds them
        hit = both & (inter * T.denominator >= T.numerator * big)
        tp = np.bincount(pd[hit] * R + pr[hit], minlength=D * R).reshape(D, R)
        out[..., t, 0] = np.where(n_det > 0, tp / np.maximum(n_det, 1), 1.0)
        out[..., t, 1] = np.where(n_true > 0, tp / np.maximum(n_true, 1), 1.0)
    return out


def _frame_sums(n: int, probabilities, X, n_gcff: int, cuts):
    """One frame's labels at each cut (average linkage run once) and their
    :func:`frame_agreement` with GCFF's partition at each setting of the features' grid:
    ``(labels, array (cuts, settings, T, 2))``."""
    path = linkage_path(n, probabilities)
    labels = [cut_path(n, path, t) for t in cuts]
    return labels, frame_agreement(labels, gcff_partitions(n, X, n_gcff))


def _agreement(mean, cuts) -> dict:
    """``{threshold: {T: F1 of the cut against the best-agreeing GCFF setting}}`` from the
    frames' mean precision and recall ``(cuts, settings, T, 2)`` (the protocol's F1 with
    GCFF's groups in the place of the truth)."""
    p, r = mean[..., 0], mean[..., 1]
    f1 = np.where(p + r > 0, 2 * p * r / np.where(p + r > 0, p + r, 1.0), 0.0).max(axis=1)
    return {float(t): {T: float(f1[c, k]) for k, T in enumerate(T_KEYS)} for c, t in enumerate(cuts)}


def _pick(table: dict, T: str, prefer: float) -> float:
    """The threshold with the highest score at T; ties to the one nearest ``prefer``."""
    return max(table, key=lambda t: (round(table[t][T], 9), -abs(t - prefer), -t))


def label_free_thresholds(frames, probabilities, features, n_gcff: int, thresholds, prefer=None):
    """The label-free cut of each T (see the module docstring): a pure function of
    unlabelled frames (their positions and orientations), the detector's pair
    probabilities and features of them.

    Parameters
    ----------
    frames : sequence of Frame
        Only ``ids``, ``n_people`` are read (labels, if any, are ignored).
    probabilities, features : sequences, one array a frame
        The detector's pair probabilities and pair features (triu order).
    n_gcff : int
        How many GCFF co-membership columns end the features.
    thresholds : sequence of float
        The cuts to choose from.
    prefer : dict, optional
        ``{T: threshold}`` that ties go to (default 0.5).

    Returns
    -------
    chosen : dict ``{T: threshold}``
    table : dict ``{threshold: {T: agreement}}``
    """
    keep = [k for k, f in enumerate(frames) if f.n_people >= 2]
    if not keep:
        raise ValueError("label-free calibration needs frames with two or more people")
    frames = [frames[k] for k in keep]
    probabilities = [probabilities[k] for k in keep]
    features = [features[k] for k in keep]
    sums = sum(_frame_sums(f.n_people, p, X, n_gcff, thresholds)[1]
               for f, p, X in zip(frames, probabilities, features))
    table = _agreement(sums / len(frames), thresholds)
    prefer = prefer or {}
    return {T: _pick(table, T, prefer.get(T, 0.5)) for T in T_KEYS}, table


# ----------------------------------------------------------------------------- calibration

def _logit(p):
    p = np.clip(np.asarray(p, dtype=float), 1e-12, 1 - 1e-12)
    return np.clip(np.log(p) - np.log1p(-p), -_LOGIT_CLIP, _LOGIT_CLIP)


def _design(p, G):
    return np.column_stack([np.ones(len(p)), _logit(p), np.asarray(G, dtype=float).reshape(len(p), -1)])


def fit_calibration(p, G, y, ridge: float = ADAPT_RIDGE, iters: int = 100) -> dict:
    """Per-room calibration of pair probabilities ``p`` (see the module docstring).

    Minimises the summed log loss of ``sigmoid(a + b logit p + G w)`` on labels ``y``
    plus ``ridge / 2 * |(a, b, w) - (0, 1, 0)|²`` by Newton's method (a strictly convex
    problem: one answer, reached deterministically).

    Returns
    -------
    dict
        ``{"intercept": a, "scale": b, "gcff": [w...]}``, plain floats.
    """
    Z = _design(p, G)
    y = np.asarray(y, dtype=float).reshape(-1)
    if len(y) != len(Z):
        raise ValueError(f"{len(Z)} pairs but {len(y)} labels")
    prior = np.zeros(Z.shape[1])
    prior[1] = 1.0
    th = prior.copy()
    for _ in range(iters):
        s = np.clip(Z @ th, -35, 35)
        q = 1.0 / (1.0 + np.exp(-s))
        grad = Z.T @ (q - y) + ridge * (th - prior)
        H = (Z * (q * (1 - q))[:, None]).T @ Z + ridge * np.eye(len(th))
        step = np.linalg.solve(H, grad)
        th = th - step
        if np.max(np.abs(step)) < 1e-10:
            break
    return {"intercept": float(th[0]), "scale": float(th[1]), "gcff": [float(v) for v in th[2:]]}


def apply_calibration(calibration: dict, p, G) -> np.ndarray:
    """The calibrated probabilities of :func:`fit_calibration`'s model."""
    p = np.asarray(p, dtype=float).reshape(-1)
    if len(p) == 0:
        return p
    w = np.r_[calibration["intercept"], calibration["scale"], calibration["gcff"]]
    s = np.clip(_design(p, G) @ w, -35, 35)
    return 1.0 / (1.0 + np.exp(-s))


# ----------------------------------------------------------------------------- the two remedies

def _new_detector(det):
    new = copy.copy(det)
    new.thresholds_ = dict(det.thresholds_)
    new.history = copy.deepcopy(det.history)
    new.calibration_ = None if det.calibration_ is None else copy.deepcopy(det.calibration_)
    return new


def _pair_targets(frame) -> np.ndarray:
    """1 for each pair (triu order) in the same true group of two or more (as the
    detector's training targets)."""
    lab = frame.group_labels()
    i, j = np.triu_indices(frame.n_people, 1)
    return ((lab[i] == lab[j]) & (lab[i] >= 0)).astype(int)


def calibrate(det, frames, T=None, cache=None):
    """A copy of ``det`` whose cut for each T is the label-free one of ``frames``
    (:func:`label_free_thresholds`; any labels they carry are not read). ``T``: the
    threshold the copy uses (``det.T`` of the copy; default: the same as ``det``'s)."""
    det._fitted()
    frames = [f for f in as_frames(frames) if f.n_people >= 2]
    feats = [det._features(f, cache) for f in frames]
    probs = [det._probabilities(X) for X in feats]
    chosen, table = label_free_thresholds(frames, probs, feats, len(det.gcff_grid), det.CUTS,
                                          prefer=det.thresholds_)
    new = _new_detector(det)
    new.thresholds_ = {key: float(chosen[key]) for key in T_KEYS}
    if T is not None:
        new.T = t_key(T)
    new.history["calibrated"] = {"rule": "label-free: best agreement with GCFF over its grid",
                                 "frames": len(frames), "thresholds": dict(new.thresholds_)}
    return new


class OnlineCalibration:
    """:func:`calibrate`'s label-free cut, re-chosen on every frame from the frames seen so far.

    ``calibrate`` reads a room's frames all at once. A robot meets them one at a time:
    :meth:`update` takes each frame in time order, adds it to what the rule has seen (its
    agreement with GCFF at every cut and setting, the frame's labels never read) and cuts
    it where the rule now picks. So frame ``t``'s groups are those of
    ``det.calibrate(frames[:t + 1])`` on frame ``t``, at the cost of one frame instead of
    ``t``. Left out of training, this gives each room 0.822 / 0.576 (mean F1 T=2/3 / T=1
    over the four datasets, every frame), against 0.805 / 0.549 for the trained cut and
    0.829 / 0.593 for ``calibrate`` on the whole sequence, which reads frames not yet seen
    (``benchmarks/newroom_bounds.py``, section 5).

    Parameters
    ----------
    detector : AffinityDetector
        The fitted pair detector (left unchanged); before any frame of two or more people,
        its own cuts are used.
    T : {"2/3", "1"}, optional
        Which T's cut :meth:`update` answers with (default: the detector's ``T``, read at
        each update); the rule keeps both (:attr:`thresholds_`).

    Attributes
    ----------
    thresholds_ : dict ``{T: cut}``
        The cuts chosen from the frames seen so far.
    frames_seen : int
        Frames of two or more people read so far.
    """

    def __init__(self, detector, T=None):
        if not (hasattr(detector, "calibrate") and hasattr(detector, "gcff_grid")):
            raise ValueError(f"OnlineCalibration needs the pair detector (AffinityDetector), got {type(detector).__name__}")
        detector._fitted()
        self.detector = detector
        self._T = t_key(T) if T is not None else None
        self.reset()

    @property
    def T(self) -> str:
        """The T whose cut :meth:`update` answers with: the one given, else the detector's
        ``T`` at each update (so that ``det.T = "1"`` is followed, as a plain tracker does)."""
        return self._T if self._T is not None else self.detector.T

    @T.setter
    def T(self, value) -> None:
        self._T = None if value is None else t_key(value)

    def reset(self) -> None:
        """Forget every frame seen (the detector's own cuts again)."""
        det = self.detector
        self.thresholds_ = {key: float(det.thresholds_[key]) for key in T_KEYS}
        self.frames_seen = 0
        # summed precision and recall of each cut against each GCFF setting, each T
        self._sums = np.zeros((len(det.CUTS), len(det.gcff_grid), len(T_KEYS), 2))

    def update(self, frame, cache=None) -> list:
        """This frame's groups (tuples of ids, singletons included) at the cut the rule
        picks once it has seen this frame (anything with ``ids``, ``xy``, ``yaw``)."""
        from ..datasets import Frame

        if not isinstance(frame, Frame):
            frame = Frame(timestamp=getattr(frame, "timestamp", None), ids=frame.ids, xy=frame.xy, yaw=frame.yaw)
        det = self.detector
        if frame.n_people < 2:
            return [(int(i),) for i in frame.ids]
        X = det._features(frame, cache)
        labels, agreement = _frame_sums(frame.n_people, det._probabilities(X), X, len(det.gcff_grid), det.CUTS)
        self._sums += agreement
        self.frames_seen += 1
        table = _agreement(self._sums / self.frames_seen, det.CUTS)
        self.thresholds_ = {key: float(_pick(table, key, float(det.thresholds_[key]))) for key in T_KEYS}
        return labels_to_groups(frame.ids, labels[list(table).index(self.thresholds_[self.T])])


def fit_rung(frames, feats, raw, G, ridge: float, n_gcff: int, cuts):
    """One rung of :func:`adapt`'s ladder on annotated ``frames``: the calibration with
    penalty ``ridge`` (``inf``: none) of the raw pair probabilities ``raw`` on the columns
    ``G`` (one array a frame: the GCFF co-memberships, or any columns put in their place),
    then each T's cut chosen by F1 on the frames, ties to their label-free cut.

    Returns
    -------
    calibration : dict or None
    probs : list of arrays
        The frames' calibrated probabilities.
    thresholds : dict ``{T: cut}``
    table : dict ``{cut: {T: F1 on the frames}}``
    """
    if np.isfinite(ridge):
        y = np.concatenate([_pair_targets(f) for f in frames])
        cal = fit_calibration(np.concatenate(raw), np.vstack(G), y, ridge)
        probs = [apply_calibration(cal, p, g) for p, g in zip(raw, G)]
    else:
        cal, probs = None, raw
    lf, _ = label_free_thresholds(frames, probs, feats, n_gcff, cuts)
    truth = [f.groups for f in frames]
    table = {}
    for t, groups in sweep_cuts(frames, probs, cuts).items():
        s = score_both(truth, groups)
        table[t] = {key: s[f"T={key}"].f1 for key in T_KEYS}
    return cal, probs, {key: float(_pick(table, key, lf[key])) for key in T_KEYS}, table


def adapt(det, frames, T=None, cache=None, ridges=ADAPT_RIDGES):
    """A copy of ``det`` adapted to a room from its annotated ``frames`` (see the module
    docstring): the pair probabilities calibrated for the room (or left as they are, where
    the frames' F1 chooses the last of ``ridges``, no calibration), then each T's cut
    re-tuned on the frames (both: the calibration moves the probabilities under both).
    ``T``: the threshold the copy uses (default: the same as ``det``'s).

    Raises
    ------
    ValueError
        If a frame has no annotation, or no frame has two or more people.
    """
    det._fitted()
    frames = as_frames(frames)
    for f in frames:
        if not f.annotated:
            raise ValueError(f"frame {f.timestamp!r} has no annotated groups: adapt needs labelled frames")
    frames = [f for f in frames if f.n_people >= 2]
    if not frames:
        raise ValueError("adapt needs annotated frames with two or more people")
    n_gcff = len(det.gcff_grid)
    feats = [det._features(f, cache) for f in frames]
    base = _new_detector(det)
    base.calibration_ = None
    raw = [base._probabilities(X) for X in feats]
    G = [Xf[:, Xf.shape[1] - n_gcff:] for Xf in feats]
    tried = []
    for ridge in ridges:
        cal, probs, thr, table = fit_rung(frames, feats, raw, G, ridge, n_gcff, det.CUTS)
        tried.append((round(sum(table[thr[key]][key] for key in T_KEYS), 9), ridge, cal, thr, table))
    # the best summed F1; ties to the stronger penalty (later in the ladder)
    score, ridge, cal, thr, table = max(reversed(tried), key=lambda r: r[0])
    new = _new_detector(det)
    new.calibration_ = cal
    new.thresholds_ = thr
    if T is not None:
        new.T = t_key(T)
    new.history["adapted"] = {"frames": len(frames), "pairs": int(sum(len(p) for p in raw)),
                              "ridge": float(ridge) if np.isfinite(ridge) else None,
                              "calibration": cal, "thresholds": dict(thr),
                              "f1_on_frames": {k: round(table[thr[k]][k], 4) for k in T_KEYS},
                              "ridges_tried": {str(r[1]): r[0] for r in tried}}
    return new
