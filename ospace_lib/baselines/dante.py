"""DANTE, the learned baseline: a network scores every pair of people, dominant sets group them.

Swofford et al., "Improving Social Awareness Through DANTE: Deep Affinity Network for
Clustering Conversational Interactants" (CSCW 2020), written here from the paper's
description and the facts of its reference code (``docs/method.md``):

1. **Pair-centred coordinates** (:func:`pair_features`). For every ordered pair (i, j) of
   people in a frame the origin moves to the pair's midpoint and the floor turns so that
   the x axis runs from j to i; each person becomes ``(x, y, cos θ, sin θ)`` in that frame,
   θ turned with it. Nothing of the room is left: moving or turning the floor changes
   no input (up to float rounding).
2. **Dyad branch**: i and j pass through the same small per-person layers (1x1
   convolutions, i.e. one dense layer applied to each person: 16 then 64 units); their
   outputs are concatenated, i first (or, ``symmetric=True``, max-pooled over the two).
3. **Context branch**: every other person of the frame within reach of the pair (their
   neighbourhood, :data:`CONTEXT_REACH`; on the datasets, everyone) passes through shared
   per-person layers (64 then 128 units) and a max over them gives a vector independent
   of their order and number. The reference fills a fixed number of slots, an empty slot with a
   copy of a real other person so that the max is unchanged; here the max runs over the
   real people only (a mask), which is the same max without the copies. A pair alone in
   its frame has no context: its context vector is zero (the reference puts a dummy
   person 50 km away instead).
4. Both branches concatenated, dense layers (512, 256) and one sigmoid: the affinity of
   i and j. After every layer: ReLU, batch normalisation, dropout (0.13); L2 on the
   weights (1e-7); Adam with the reference's learning-rate decay and gradient clipping,
   batches of 1024 pairs; binary cross-entropy against "i and j are in the same group
   of two or more".
5. **Flip augmentation**: flipping the room (across either axis) is a reflection of the
   floor, and in pair-centred coordinates every reflection of the floor becomes the
   reflection across the pair's own axis, ``y -> -y, sin θ -> -sin θ``; flipping across
   both axes is a half turn, which pair-centred coordinates do not see. So the room's
   four flips give exactly two different training examples per ordered pair, and that
   mirror is what ``flip=True`` adds (as the reference does).
6. **Groups** (:func:`dominant_sets`): the affinities of (i, j) and (j, i) are averaged
   into a symmetric matrix, and dominant sets (Pavan and Pelillo; Hung and Kröse 2011)
   peel the frame: replicator dynamics find the most cohesive set of the people left,
   it is taken out, and so on. The reference keeps every set it peels; here a set is a
   group only if its cohesion (mean affinity between its members) reaches a threshold,
   tuned on validation frames for each match threshold T (threshold 0 is the
   reference's rule). Replicator dynamics start from the barycentre (the reference
   starts from a random point), so grouping is deterministic.
7. **Model selection**: :meth:`DanteDetector.fit` keeps the epoch with the best
   validation F1 at T=1 (``select="f1"``, as the reference does), or the best validation
   loss (``select="loss"``), and stops after ``patience`` epochs without improvement.

The defaults are one of the reference's own Cocktail Party architectures (the network
its authors kept for their first fold: dyad 16, 64; context 64, 128; dense 512, 256;
dropout 0.13; L2 1e-7). The reference drew a random architecture per run and kept, per
fold, the best of many runs of up to 600 epochs; here the learning rate is ten times
higher (1e-3 instead of 1e-4) and training stops after at most 40 epochs, so that a fold
trains within a minute on one CPU core (``benchmarks/bench_dante.py``: 24 s for DANTE's
first fold of Cocktail Party).
"""

from __future__ import annotations

import contextlib
import copy
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from ..checkpoint import CheckpointError, build_detector, check_thresholds, register_kind, require, write_checkpoint
from ..detection import T_KEYS, Detection, Detector, as_frames, proposal_centres, same_exactly
from ..groups import labels_to_groups
from ..metrics import T_ALL, T_CARD, Score, match_frame
from ..neighbourhoods import neighbourhoods
from ..validation import (check_annotated, check_number, check_positions, check_switch, check_whole, frame_positions,
                          naming_frame)

__all__ = ["pair_features", "mirror", "pair_targets", "dominant_sets", "groups_from_sets", "DanteDetector",
           "CHECKPOINT_KIND", "FEATURES", "THRESHOLDS", "DS_TOL", "DS_MAX_ITER", "DS_SUPPORT"]

#: The ``kind`` in a DANTE checkpoint's manifest.
CHECKPOINT_KIND = "ospace-dante"
#: The most people in a frame DANTE scores (see ``DanteDetector._pair_probabilities``):
#: its cost grows as P^3, about 22 s at 200 people on one core (`benchmarks/bench_dante.py --crowd`).
MAX_PEOPLE = 250
#: Frames of more (pair, other person) cells than this are scored a block of pairs at a
#: time: the network's widest layer then holds at most about 256 MB.
BLOCK = 500_000
#: Metres: a pair's context is the others of its neighbourhood, the people joined to i or j
#: through anyone closer than this (on every frame of the four datasets, everyone else in
#: the frame). People out of reach change nothing: in pair-centred metres, someone far
#: away would dominate the context's max.
CONTEXT_REACH = 6.0
#: What each person is in pair-centred coordinates.
FEATURES = ("x", "y", "cos", "sin")
#: Replicator dynamics stop when no weight moves by more than this, or after this many
#: steps; weights above the support threshold are members (the reference's 1e-5).
DS_TOL, DS_MAX_ITER, DS_SUPPORT = 1e-8, 1000, 1e-5
#: The cohesion thresholds tuned on validation frames (0: every peeled set is a group).
THRESHOLDS = tuple(float(t) for t in np.round(np.arange(0.0, 0.96, 0.05), 2))


# ------------------------------------------------------------------------------ features
def pair_features(xy, yaw, *, validate: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pair-centred coordinates of every ordered pair of people in one frame.

    For the pair (i, j) the origin is their midpoint and the x axis points from j to i
    (a rotation, not a reflection: y is x turned a quarter counter-clockwise). Two people
    on the same spot have no direction between them; the floor's x axis is used.

    Parameters
    ----------
    xy : array (P, 2)
        Positions in metres.
    yaw : array (P,)
        Orientations in radians.
    validate : bool, default True
        Check the arrays first (:func:`~ospace_lib.validation.check_positions`); ``False``
        only for arrays that check already returned.

    Returns
    -------
    dyad : ndarray (P*(P-1), 2, 4)
        i then j, each ``(x, y, cos θ, sin θ)`` in the pair's frame (:data:`FEATURES`).
    context : ndarray (P*(P-1), P-2, 4)
        Everyone else, in the order of the frame.
    i, j : ndarray of int (P*(P-1),)
        The pair of each row: all ordered pairs, ``i`` major (``(0, 1), (0, 2), ...``).
    """
    if validate:
        xy, yaw = check_positions(xy, yaw)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    P = len(xy)
    i, j = np.nonzero(~np.eye(P, dtype=bool))
    dyad, context = _pair_rows(xy, yaw, i, j)
    return dyad, context, i, j


def _pair_rows(xy, yaw, i, j) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pair_features`' dyad and context rows of the ordered pairs ``(i, j)`` alone
    (checked arrays), so that a crowd's rows can be built a block at a time."""
    P = len(xy)
    n = len(i)
    if n == 0:
        return np.zeros((0, 2, 4)), np.zeros((0, max(P - 2, 0), 4))
    d = xy[i] - xy[j]
    dist = np.hypot(d[:, 0], d[:, 1])
    same = dist < 1e-12
    ux = np.where(same, 1.0, d[:, 0] / np.where(same, 1.0, dist))
    uy = np.where(same, 0.0, d[:, 1] / np.where(same, 1.0, dist))
    mid = 0.5 * (xy[i] + xy[j])
    rel = xy[None, :, :] - mid[:, None, :]                       # (n, P, 2)
    x = rel[..., 0] * ux[:, None] + rel[..., 1] * uy[:, None]
    y = -rel[..., 0] * uy[:, None] + rel[..., 1] * ux[:, None]
    c, s = np.cos(yaw)[None, :], np.sin(yaw)[None, :]
    cos = c * ux[:, None] + s * uy[:, None]                       # cos(θ - φ), φ the pair's direction
    sin = s * ux[:, None] - c * uy[:, None]                       # sin(θ - φ)
    feats = np.stack([x, y, cos, sin], axis=-1)                   # (n, P, 4)
    rows = np.arange(n)
    dyad = np.stack([feats[rows, i], feats[rows, j]], axis=1)
    context = feats[rows[:, None], _others(P, i, j)]
    return dyad, context


def _others(P, i, j) -> np.ndarray:
    """``(n, P - 2)``: for each pair ``(i, j)`` of a frame of ``P`` people, everyone else,
    in the order of the frame (the order of a pair's context rows)."""
    n = len(i)
    others = np.ones((n, P), dtype=bool)
    rows = np.arange(n)
    others[rows, i] = False
    others[rows, j] = False
    return np.nonzero(others)[1].reshape(n, P - 2)


def _context_mask(hood, i, j) -> np.ndarray:
    """Which of each pair's context rows (:func:`_others`) stand in i's or j's
    neighbourhood (``hood``: each person's neighbourhood label)."""
    k = _others(len(hood), i, j)
    return (hood[k] == hood[i][:, None]) | (hood[k] == hood[j][:, None])


def _hoods(xy) -> np.ndarray:
    """Each person's neighbourhood label at :data:`CONTEXT_REACH`."""
    return neighbourhoods(xy, None, CONTEXT_REACH)


def mirror(features: np.ndarray) -> np.ndarray:
    """Pair-centred features reflected across the pair's axis (``y -> -y``, ``sin θ -> -sin θ``):
    what every flip of the room is in pair-centred coordinates."""
    out = np.array(features, dtype=float, copy=True)
    out[..., 1] *= -1
    out[..., 3] *= -1
    return out


def pair_targets(frame) -> np.ndarray:
    """1 for each ordered pair (in :func:`pair_features` order) in the same true group of two or more."""
    lab = np.asarray(frame.group_labels())
    i, j = np.nonzero(~np.eye(len(lab), dtype=bool))
    return ((lab[i] == lab[j]) & (lab[i] >= 0)).astype(np.float32)


# -------------------------------------------------------------------------- dominant sets
def _replicator(B: np.ndarray, x: np.ndarray, tol: float, max_iter: int) -> np.ndarray:
    """Discrete replicator dynamics ``x <- x * (B x) / (x' B x)`` on a batch of frames.

    Each frame stops on its own (when no weight moves by more than ``tol``) and is then
    frozen, so a frame gets the same result in any batch: every operation works on one
    frame's row at a time.
    """
    done = np.zeros(len(x), dtype=bool)
    for _ in range(max_iter):
        Bx = (B * x[:, None, :]).sum(axis=-1)
        xBx = (x * Bx).sum(axis=-1)
        ok = xBx > 0
        new = np.where(ok[:, None], x * Bx / np.where(ok, xBx, 1.0)[:, None], x)
        moved = np.abs(new - x).max(axis=-1) if x.shape[1] else np.zeros(len(x))
        x = np.where(done[:, None], x, new)
        done |= (moved <= tol) | ~ok
        if done.all():
            break
    return x


def _peel(A: np.ndarray, valid: np.ndarray, tol: float, max_iter: int, support: float) -> list:
    """Dominant sets of a batch of affinity matrices (F, P, P), people ``valid`` (F, P)."""
    F, P = valid.shape
    A = np.where(np.eye(P, dtype=bool)[None], 0.0, np.clip(A, 0.0, None))
    remaining = valid.copy()
    out = [[] for _ in range(F)]
    while True:
        live = remaining.sum(axis=1) >= 2
        B = A * (remaining[:, :, None] & remaining[:, None, :])
        live &= B.sum(axis=(1, 2)) > 0        # no affinity left among them: all alone
        if not live.any():
            return out
        idx = np.flatnonzero(live)
        r = remaining[idx].astype(float)
        x = _replicator(B[idx], r / r.sum(axis=1, keepdims=True), tol, max_iter)
        for row, f in enumerate(idx):
            members = np.flatnonzero((x[row] > support) & remaining[f])
            if len(members) < 2:     # cannot happen with x'Bx > 0, kept as a guard
                remaining[f] = False
                continue
            sub = B[f][np.ix_(members, members)]
            cohesion = float(sub.sum() / (len(members) * (len(members) - 1)))
            out[f].append((tuple(int(m) for m in members), cohesion))
            remaining[f, members] = False


def dominant_sets(A, *, tol: float = DS_TOL, max_iter: int = DS_MAX_ITER, support: float = DS_SUPPORT
                  ) -> list[tuple[tuple, float]]:
    """Peel a symmetric affinity matrix into dominant sets, most cohesive first.

    Replicator dynamics, started from the barycentre of the people left, converge to a
    local maximiser of ``x' A x`` on the simplex; its support (weights above ``support``)
    is a dominant set: people whose affinities to each other are high relative to their
    affinities to anyone outside it. The set is taken out and the rest peeled the same
    way, until fewer than two people, or no affinity among them, are left.

    Parameters
    ----------
    A : array (P, P)
        Non-negative affinities, symmetric; the diagonal is ignored.
    tol : float, default 1e-8
        Stop when no weight moves by more than this.
    max_iter : int, default 1000
        At most this many steps (a few near-ties converge slowly; on Cocktail Party 1000
        steps and 5000 give the same sets in 315 of 320 frames, at a fifth of the cost).
    support : float, default 1e-5
        Weights above this are members (the reference's value).

    Returns
    -------
    list of (members, cohesion)
        ``members`` a tuple of person indices (ascending), ``cohesion`` the mean affinity
        between two of them. People in no set are alone. :func:`groups_from_sets` keeps
        the sets cohesive enough to be groups.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"affinities must be a square (P, P) matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError("affinities must be finite")
    if not np.allclose(A, A.T, atol=1e-9):
        raise ValueError("affinities must be symmetric (average A and A.T)")
    P = len(A)
    return _peel(A[None], np.ones((1, P), dtype=bool), tol, max_iter, support)[0]


def groups_from_sets(sets, threshold: float) -> list[list[int]]:
    """The dominant sets whose cohesion reaches ``threshold``, as groups of person indices
    (singletons dropped)."""
    return [list(m) for m, c in sets if len(m) >= 2 and c >= threshold]


# ------------------------------------------------------------------------------- network
def _torch():
    import torch

    return torch


def _build_net(dyad_filters, context_filters, dense_units, dropout, symmetric, context):
    torch = _torch()
    nn = torch.nn

    def after(w):
        # ReLU (before), batch normalisation, dropout; the reference puts dropout before
        # batch normalisation, with Keras' slower running averages: tried here, it
        # validated worse (Cocktail Party fold 2: validation MSE 0.21 against 0.17)
        return [nn.BatchNorm1d(w), nn.Dropout(dropout)]

    def pointwise(widths):
        layers, w0 = [], len(FEATURES)
        for w in widths:
            layers += [nn.Linear(w0, w), nn.ReLU(), *after(w)]
            w0 = w
        return nn.Sequential(*layers)

    class DanteNet(nn.Module):
        """The pair network; ``forward(dyad, context, mask)`` gives one logit a pair."""

        def __init__(self):
            super().__init__()
            self.dyad = pointwise(dyad_filters)
            width = dyad_filters[-1] * (1 if symmetric else 2)
            if context:
                self.context = pointwise(context_filters)
                self.context_pool = nn.Sequential(*after(context_filters[-1]))
                width += context_filters[-1]
            layers = []
            for w in dense_units:
                layers += [nn.Linear(width, w), nn.ReLU(), *after(w)]
                width = w
            self.head = nn.Sequential(*layers)
            self.out = nn.Linear(width, 1)
            for m in self.modules():
                if isinstance(m, nn.Linear):
                    nn.init.kaiming_normal_(m.weight, nonlinearity="relu")   # he_normal, as the reference
                    nn.init.zeros_(m.bias)
            nn.init.xavier_normal_(self.out.weight)                           # glorot_normal

        def forward(self, dyad, ctx, mask):
            n = dyad.shape[0]
            d = self.dyad(dyad.reshape(2 * n, -1)).reshape(n, 2, -1)
            d = d.amax(dim=1) if symmetric else d.reshape(n, -1)
            parts = [d]
            if context:
                width = context_filters[-1]
                pooled = dyad.new_zeros((n, width))
                if mask.any():
                    h = self.context(ctx[mask])
                    full = h.new_full((n, ctx.shape[1], width), float("-inf"))
                    full[mask] = h
                    pooled = torch.where(mask.any(dim=1, keepdim=True), full.amax(dim=1), pooled)
                parts.append(self.context_pool(pooled))
            return self.out(self.head(torch.cat(parts, dim=1))).reshape(n)

    return DanteNet()


@contextlib.contextmanager
def _torch_threads(n):
    """torch computes on ``n`` threads inside the block (None: as it is); the setting is restored."""
    torch = _torch()
    old = torch.get_num_threads()
    if n is None or n == old:
        yield
        return
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(old)


def _tuple_of_widths(name, v) -> tuple:
    try:
        if isinstance(v, (str, bytes)) or any(isinstance(w, (bool, np.bool_, str)) for w in v):
            raise TypeError
        t = tuple(int(w) for w in v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of layer widths, got {v!r}") from None
    if not t or any(w < 1 or w > 8192 for w in t) or any(int(w) != w for w in v):
        raise ValueError(f"{name} must be one or more positive whole widths (at most 8192), got {v!r}")
    return v if same_exactly(v, t) else t     # kept as given where it is this tuple (sklearn's clone)


class _Examples:
    """Pair examples of many frames, packed for the network (context padded and masked)."""

    def __init__(self, frames, flip: bool = False, targets: bool = True):
        dy, cx, ms, ys, owner = [], [], [], [], []
        self.sizes, self.hoods, self.same = [], [], []   # the last two: frames of two or more
        for k, f in enumerate(frames):
            d, c, i, j = pair_features(f.xy, f.yaw, validate=False)
            self.sizes.append(f.n_people)
            if not len(d):
                continue
            hood = _hoods(f.xy)
            self.hoods.append(hood)
            self.same.append(hood[i] == hood[j])
            dy.append(d)
            cx.append(c)
            ms.append(_context_mask(hood, i, j))
            owner.append(np.full(len(d), k))
            if targets:
                ys.append(pair_targets(f))
        if flip and dy:
            dy = dy + [mirror(d) for d in dy]
            cx = cx + [mirror(c) for c in cx]
            ms = ms + ms
            ys = ys + ys
            owner = owner + owner
        M = max([c.shape[1] for c in cx], default=0)
        n = sum(len(d) for d in dy)
        width = dy[0].shape[2] if dy else len(FEATURES)    # a row's numbers, as pair_features gives them
        self.dyad = np.zeros((n, 2, width), np.float32)
        self.context = np.zeros((n, M, width), np.float32)
        self.mask = np.zeros((n, M), bool)
        at = 0
        for d, c, m in zip(dy, cx, ms):
            self.dyad[at:at + len(d)] = d
            self.context[at:at + len(d), :c.shape[1]] = c
            self.mask[at:at + len(d), :c.shape[1]] = m
            at += len(d)
        self.y = np.concatenate(ys).astype(np.float32) if ys else np.zeros(0, np.float32)
        self.owner = np.concatenate(owner) if owner else np.zeros(0, int)

    def __len__(self):
        return len(self.dyad)

    def frame_hoods(self) -> list:
        """Each frame's neighbourhood labels (None for a frame of fewer than two people)."""
        hoods = iter(self.hoods)
        return [next(hoods) if P >= 2 else None for P in self.sizes]

    def tensors(self):
        torch = _torch()
        return (torch.from_numpy(self.dyad), torch.from_numpy(self.context), torch.from_numpy(self.mask),
                torch.from_numpy(self.y))


def _affinity_matrix(P: int, prob) -> np.ndarray:
    """The (P, P) matrix of ordered-pair probabilities (pair_features order), symmetrised;
    zero diagonal."""
    A = np.zeros((P, P))
    i, j = np.nonzero(~np.eye(P, dtype=bool))
    A[i, j] = prob
    return 0.5 * (A + A.T)


def _frame_sets(sizes, probs, tol, max_iter, support, hoods=None) -> list:
    """Dominant sets of many frames, batched by frame size (the same sets as one frame at a
    time), each neighbourhood of a frame (``hoods``: one label array a frame, or None) peeled
    on its own: people out of reach of each other share no set, and do not change each
    other's sets."""
    out = [[] for _ in sizes]
    by_size = {}
    for k, P in enumerate(sizes):
        if P < 2:
            continue
        hood = None if hoods is None else np.asarray(hoods[k])
        if hood is None or not len(hood) or hood.max() == 0:
            by_size.setdefault(P, []).append((k, np.ones(P, dtype=bool)))
        else:
            for c in range(int(hood.max()) + 1):
                if np.count_nonzero(hood == c) >= 2:
                    by_size.setdefault(P, []).append((k, hood == c))
    for P, entries in by_size.items():
        mats = {k: _affinity_matrix(P, probs[k]) for k, _ in entries}
        A = np.stack([mats[k] for k, _ in entries])
        valid = np.stack([v for _, v in entries])
        for (k, _), s in zip(entries, _peel(A, valid, tol, max_iter, support)):
            out[k] = out[k] + s
    return out


@register_kind(CHECKPOINT_KIND)
class DanteDetector(Detector):
    """DANTE: a pair network on pair-centred coordinates, grouped by dominant sets.

    Parameters
    ----------
    dyad_filters : sequence of int, default (16, 64)
        Widths of the per-person layers of the dyad branch (the paper's Dyad Transform).
    context_filters : sequence of int, default (64, 128)
        Widths of the per-person layers of the context branch (the paper's Context
        Transform), followed by a max over the other people.
    dense_units : sequence of int, default (512, 256)
        Widths of the dense layers on both branches' outputs (the paper's final MLP).
    dropout : float, default 0.13
        Dropout after every layer.
    l2 : float, default 1e-7
        L2 penalty ``l2 * sum(w**2)`` on every weight matrix (the reference's ``reg``).
    symmetric : bool, default False
        Max-pool the dyad branch over i and j instead of concatenating them.
    context : bool, default True
        Use the context branch (False: the paper's "no context" ablation).
    lr : float, default 1e-3
        Adam's learning rate (the reference: 1e-4 for up to 600 epochs).
    lr_decay : float, default 1e-5
        The learning rate after t steps is ``lr / (1 + lr_decay * t)`` (as Keras' ``decay``).
    clip_value : float, default 0.5
        Gradients are clipped to ``[-clip_value, clip_value]`` (Keras' ``clipvalue``).
    batch_size : int, default 1024
    max_epochs : int, default 40
    patience : int, default 15
        Stop after this many epochs without a better validation score.
    flip : bool, default True
        Add the mirror image of every training pair (see the module docstring).
    stride : float, default 0.7
        Metres in front of each person where their o-space proposal lies; a group's
        reported centre is the mean of its members' proposals (DANTE itself finds no
        centres).
    seed : int, default 0
    threads : int or None, default 1
        torch threads while training and predicting (the setting is restored afterwards;
        None leaves torch's own). The network is small: on a busy two-core machine two
        threads made one frame about 15 times slower than one thread (7 ms against 120
        ms) and a training batch about 5 times slower.

    Attributes
    ----------
    thresholds_ : dict
        The cohesion a dominant set needs to count as a group, per T, tuned on
        validation frames by :meth:`fit` (0.5 without validation frames).
    history : dict
        What training did: epochs, the epoch kept, validation scores per epoch, seconds.
    """

    CHECKPOINT_KIND = CHECKPOINT_KIND

    def __init__(self, dyad_filters=(16, 64), context_filters=(64, 128), dense_units=(512, 256),
                 dropout: float = 0.13, l2: float = 1e-7, symmetric: bool = False, context: bool = True,
                 lr: float = 1e-3, lr_decay: float = 1e-5, clip_value: float = 0.5, batch_size: int = 1024,
                 max_epochs: int = 40, patience: int = 15, flip: bool = True, stride: float = 0.7, seed: int = 0,
                 threads: int | None = 1):
        self.dyad_filters = _tuple_of_widths("dyad_filters", dyad_filters)
        self.context_filters = _tuple_of_widths("context_filters", context_filters)
        self.dense_units = _tuple_of_widths("dense_units", dense_units)
        self.dropout = check_number(dropout, "dropout")
        self.l2 = check_number(l2, "l2")
        self.symmetric = check_switch(symmetric, "symmetric")
        self.context = check_switch(context, "context")
        self.lr = check_number(lr, "lr")
        self.lr_decay = check_number(lr_decay, "lr_decay")
        self.clip_value = check_number(clip_value, "clip_value")
        self.batch_size = check_whole(batch_size, "batch_size")
        self.max_epochs = check_whole(max_epochs, "max_epochs")
        self.patience = check_whole(patience, "patience")
        self.flip = check_switch(flip, "flip")
        self.stride = check_number(stride, "stride")
        self.seed = check_whole(seed, "seed", -2 ** 63, 2 ** 64 - 1)      # what torch's generator takes
        self.threads = None if threads is None else check_whole(threads, "threads", 1)
        if not all(np.isfinite(v) for v in (self.dropout, self.l2, self.lr, self.lr_decay, self.clip_value,
                                            self.stride)):
            raise ValueError("hyper-parameters must be finite numbers")
        for ok, why in [(0 <= self.dropout < 1, "dropout must be in [0, 1)"), (self.l2 >= 0, "l2 must be >= 0"),
                        (self.lr > 0, "lr must be > 0"), (self.lr_decay >= 0, "lr_decay must be >= 0"),
                        (self.clip_value > 0, "clip_value must be > 0"), (self.batch_size >= 2, "batch_size must be >= 2"),
                        (self.max_epochs >= 1, "max_epochs must be >= 1"), (self.patience >= 1, "patience must be >= 1")]:
            if not ok:
                raise ValueError(why)
        # the dominant-sets step (not constructor arguments: fixed, as the reference's)
        self.ds_tol, self.ds_max_iter, self.ds_support = DS_TOL, DS_MAX_ITER, DS_SUPPORT
        self.net_ = None
        self.thresholds_ = {"2/3": 0.5, "1": 0.5}
        self.history = {}

    def __repr__(self):
        return (f"DanteDetector(dyad_filters={self.dyad_filters}, context_filters={self.context_filters}, "
                f"dense_units={self.dense_units}, seed={self.seed}, thresholds={self.thresholds_})")

    def get_params(self, deep: bool = True) -> dict:
        """Constructor parameters (scikit-learn's signature; ``type(det)(**det.get_params())``
        is an unfitted detector with them)."""
        return {"dyad_filters": self.dyad_filters, "context_filters": self.context_filters,
                "dense_units": self.dense_units, "dropout": self.dropout, "l2": self.l2,
                "symmetric": self.symmetric, "context": self.context, "lr": self.lr, "lr_decay": self.lr_decay,
                "clip_value": self.clip_value, "batch_size": self.batch_size, "max_epochs": self.max_epochs,
                "patience": self.patience, "flip": self.flip, "stride": self.stride, "seed": self.seed,
                "threads": self.threads}

    def _new_net(self):
        return _build_net(self.dyad_filters, self.context_filters, self.dense_units, self.dropout,
                          self.symmetric, self.context)

    def _blank_net(self):
        """A network to load weights into: built without drawing from torch's global random stream."""
        with _torch().random.fork_rng(devices=[]):
            return self._new_net()

    # ------------------------------------------------------------------ training
    def fit(self, train_frames: Sequence, val_frames: Sequence = (), *, select: str = "f1",
            progress: bool = False, callback=None) -> "DanteDetector":
        """Train the pair network on annotated ``train_frames``; keep an epoch and tune the
        thresholds on ``val_frames``.

        Parameters
        ----------
        train_frames, val_frames : sequences of annotated Frame (or Datasets)
            Validation frames are scored as they are (not mirrored).
        select : {"f1", "loss", "last"}, default "f1"
            Which epoch to keep and what early stopping watches: the best validation F1 at
            T=1 (with the threshold tuned for it, as DANTE keeps its model), the lowest
            validation loss, or simply the last epoch. Without validation frames: "last".
        progress : bool, default False
            One line per epoch on stderr.
        callback : callable, optional
            ``callback(epoch, detector)`` after each epoch (1-based), the detector holding
            that epoch's network in evaluation mode (e.g. to follow test F1 in an
            experiment); its thresholds are not tuned yet.
        """
        torch = _torch()
        if select not in ("f1", "loss", "last"):
            raise ValueError(f"select must be 'f1', 'loss' or 'last', got {select!r}")
        train = [f for f in as_frames(train_frames) if f.n_people >= 2]
        val = list(as_frames(val_frames))
        check_annotated(train + val, "cannot train or validate on it")
        if not train:
            raise ValueError("no annotated frames with two or more people to train on")
        if not val:
            select = "last"
        t0 = time.time()
        tr = _Examples(train, flip=self.flip)
        if len(np.unique(tr.y)) < 2:
            raise ValueError("the training frames need pairs both in and out of groups")
        va = _Examples(val, flip=False) if val else None
        truth = [f.groups for f in val]

        with torch.random.fork_rng(devices=[]), _torch_threads(self.threads):
            torch.manual_seed(self.seed)
            gen = torch.Generator().manual_seed(self.seed)
            net = self._new_net()
            decay = [p for n, p in net.named_parameters() if n.endswith("weight") and p.ndim == 2]
            rest = [p for n, p in net.named_parameters() if not (n.endswith("weight") and p.ndim == 2)]
            # Keras adds l2 * sum(w**2) to the loss: its gradient is 2 * l2 * w, which is what
            # Adam's (coupled) weight_decay adds
            opt = torch.optim.Adam([{"params": decay, "weight_decay": 2 * self.l2},
                                    {"params": rest, "weight_decay": 0.0}], lr=self.lr)
            sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda t: 1.0 / (1.0 + self.lr_decay * t))
            loss_fn = torch.nn.BCEWithLogitsLoss()
            dy, cx, mk, y = tr.tensors()
            if va is not None:
                vdy, vcx, vmk, vy = va.tensors()
            best, best_state, best_epoch, waited = None, None, -1, 0
            log = {"train_loss": [], "val_loss": [], "val_f1_1": [], "val_f1_2/3": []}
            n = len(tr)
            for epoch in range(self.max_epochs):
                net.train()
                perm = torch.randperm(n, generator=gen)
                total = 0.0
                for s in range(0, n, self.batch_size):
                    b = perm[s:s + self.batch_size]
                    if len(b) < 2:          # batch norm needs two examples
                        continue
                    opt.zero_grad()
                    loss = loss_fn(net(dy[b], cx[b], mk[b]), y[b])
                    loss.backward()
                    torch.nn.utils.clip_grad_value_(net.parameters(), self.clip_value)
                    opt.step()
                    sched.step()
                    total += float(loss.detach()) * len(b)
                log["train_loss"].append(round(total / n, 5))
                if va is None:
                    continue
                net.eval()
                with torch.no_grad():
                    logits = torch.cat([net(vdy[s:s + 8192], vcx[s:s + 8192], vmk[s:s + 8192])
                                        for s in range(0, len(va), 8192)]) if len(va) else torch.zeros(0)
                    vloss = float(loss_fn(logits, vy)) if len(va) else 0.0
                prob = torch.sigmoid(logits).double().numpy()
                sets = _frame_sets(va.sizes, self._split(prob, va), self.ds_tol, self.ds_max_iter, self.ds_support,
                                   va.frame_hoods())
                table = self._table(val, truth, sets)
                f1 = {T: max(sc.values()) for T, sc in table.items()}
                log["val_loss"].append(round(vloss, 5))
                log["val_f1_1"].append(round(f1["1"], 5))
                log["val_f1_2/3"].append(round(f1["2/3"], 5))
                score = {"f1": f1["1"], "loss": -vloss, "last": epoch}[select]
                if progress:
                    print(f"dante epoch {epoch + 1}: loss {total / n:.4f}, val loss {vloss:.4f}, val F1 "
                          f"{f1['2/3']:.3f} (T=2/3) {f1['1']:.3f} (T=1)", file=sys.stderr, flush=True)
                if callback is not None:
                    self.net_ = net
                    callback(epoch + 1, self)
                    net.eval()
                if best is None or score > best + 1e-12:
                    best, best_epoch, waited = score, epoch, 0
                    best_state = copy.deepcopy(net.state_dict())
                else:
                    waited += 1
                    if waited >= self.patience:
                        break
            if best_state is not None:
                net.load_state_dict(best_state)
            else:
                best_epoch = len(log["train_loss"]) - 1
        net.eval()
        self.net_ = net
        self.thresholds_ = {"2/3": 0.5, "1": 0.5}      # a refit forgets the old cuts (the validation frames re-tune them)
        self.history = {"train_frames": len(train), "train_pairs": int(len(tr)), "positive_pairs": int(tr.y.sum()),
                        "val_frames": len(val), "select": select, "epochs": len(log["train_loss"]),
                        "best_epoch": best_epoch + 1, **log}
        if val:
            self.tune(val)
        self.history["seconds"] = round(time.time() - t0, 2)
        return self

    @staticmethod
    def _split(prob, ex: "_Examples") -> list:
        """Per-frame slices of a flat array of pair probabilities (0 for two people of
        different neighbourhoods, as :meth:`_pair_probabilities` gives them)."""
        out, at = [], 0
        same = iter(ex.same)
        for P in ex.sizes:
            k = P * (P - 1)
            out.append(np.where(next(same), prob[at:at + k], 0.0) if k else prob[at:at + k])
            at += k
        return out

    @staticmethod
    def _table(frames, truth, sets) -> dict:
        """``{T: {threshold: F1}}`` on annotated frames, from their dominant sets.

        A frame's detection changes only where a threshold passes one of its sets'
        cohesions, so each frame is matched (:func:`~ospace_lib.metrics.match_frame`)
        once per distinct detection, not once per threshold.
        """
        table = {"2/3": {}, "1": {}}
        Ts = {"2/3": T_CARD, "1": T_ALL}
        cache = {}
        per = {T: {thr: ([], []) for thr in THRESHOLDS} for T in table}
        for k, (f, s, g) in enumerate(zip(frames, sets, truth)):
            for thr in THRESHOLDS:
                key = (k, tuple(c >= thr for _, c in s))
                if key not in cache:
                    det = labels_to_groups(f.ids, _labels(f.n_people, groups_from_sets(s, thr)))
                    cache[key] = {T: match_frame(g, det, Ts[T]) for T in table}
                for T in table:
                    c = cache[key][T]
                    per[T][thr][0].append(c.precision)
                    per[T][thr][1].append(c.recall)
        for T in table:
            for thr, (p, r) in per[T].items():
                table[T][thr] = Score(precision=float(np.mean(p)), recall=float(np.mean(r)), frames=len(p)).f1
        return table

    def tune(self, frames: Sequence) -> dict:
        """Choose each T's cohesion threshold by F1 on annotated ``frames``; returns ``{T: {thr: F1}}``.

        In place (the step of :meth:`fit` that reads the validation frames), unlike
        ``GCFF.tune``, which returns a new GCFF: ``copy.deepcopy`` the detector first to
        keep it as it is. Ties go to the threshold nearest 0.5.
        """
        frames = check_annotated(as_frames(frames), "the cut is tuned on labelled frames")
        if not frames:
            raise ValueError("no frames to tune the cut on")
        table = self._table(frames, [f.groups for f in frames], self.frame_sets(frames))
        for T, sc in table.items():
            self.thresholds_[T] = max(sc, key=lambda t: (round(sc[t], 9), -abs(t - 0.5)))
        self.history["tuning"] = {T: {str(k): round(v, 4) for k, v in sc.items()} for T, sc in table.items()}
        self.history["val_f1_tuned"] = {T: round(table[T][self.thresholds_[T]], 4) for T in table}
        return table

    # ------------------------------------------------------------------ prediction
    def _fitted(self):
        if self.net_ is None:
            raise RuntimeError("this DanteDetector is not fitted yet: call fit() or load a checkpoint")

    def _pair_probabilities(self, xy, yaw, hood=None) -> np.ndarray:
        """Probability of each ordered pair (pair_features order) of checked arrays.

        Every pair reads the others within reach (:data:`CONTEXT_REACH`), and two people
        of different neighbourhoods, who cannot share an o-space, have probability 0. A
        frame of P people is P(P-1) rows of P-2 others: past :data:`MAX_PEOPLE` it is refused. A frame of more than
        :data:`BLOCK` (row, other) cells is scored a block of rows at a time, which bounds
        the memory and not the time. ``hood``: the frame's :func:`_hoods`, when the
        caller has them already."""
        torch = _torch()
        self._fitted()
        P = len(xy)
        if P > MAX_PEOPLE:
            raise ValueError(f"{P} people: DANTE scores each of the P(P-1) pairs against the P-2 others, a cost that "
                             f"grows as P^3; it takes at most {MAX_PEOPLE} people (the pair detector, "
                             "ospace_lib.pretrained(), takes crowds)")
        i, j = np.nonzero(~np.eye(P, dtype=bool))
        if not len(i):
            return np.zeros(0)
        step = len(i) if len(i) * (P - 2) <= BLOCK else max(1, BLOCK // (P - 2))
        hood = _hoods(xy) if hood is None else hood
        out = []
        with torch.no_grad(), _torch_threads(self.threads):
            for a in range(0, len(i), step):
                dyad, ctx = _pair_rows(xy, yaw, i[a:a + step], j[a:a + step])
                mask = _context_mask(hood, i[a:a + step], j[a:a + step])
                logits = self.net_(torch.from_numpy(dyad.astype(np.float32)),
                                   torch.from_numpy(ctx.astype(np.float32)), torch.from_numpy(mask))
                out.append(torch.sigmoid(logits).double().numpy())
        return np.where(hood[i] == hood[j], np.concatenate(out), 0.0)

    def affinity(self, xy, yaw) -> np.ndarray:
        """The symmetric (P, P) affinity matrix of one frame (mean of the two orders; 1 on the diagonal)."""
        xy, yaw = check_positions(xy, yaw)
        A = _affinity_matrix(len(xy), self._pair_probabilities(xy, yaw))
        np.fill_diagonal(A, 1.0)
        return A

    def frame_sets(self, frames) -> list:
        """The dominant sets (members, cohesion) of each frame."""
        frames = as_frames(frames)
        probs, hoods = [], []
        with _torch_threads(self.threads):
            for f in frames:
                with naming_frame(f):
                    xy, yaw = frame_positions(f)
                    hoods.append(_hoods(xy))
                    probs.append(self._pair_probabilities(xy, yaw, hoods[-1]))
        return _frame_sets([f.n_people for f in frames], probs, self.ds_tol, self.ds_max_iter, self.ds_support, hoods)

    def _check_T(self, T: str) -> str:
        if T not in self.thresholds_:
            raise ValueError(f"no threshold for T={T!r}; have {sorted(self.thresholds_)}")
        return T

    def _detect(self, xy, yaw, T, room=None) -> Detection:
        # room: pair-centred coordinates use no room map
        P = len(xy)
        hood = _hoods(xy)
        prob = self._pair_probabilities(xy, yaw, hood)
        A = _affinity_matrix(P, prob)
        sets = _frame_sets([P], [prob], self.ds_tol, self.ds_max_iter, self.ds_support, [hood])[0]
        groups = groups_from_sets(sets, self.thresholds_[T])
        aff = A.copy()
        np.fill_diagonal(aff, 1.0)
        return Detection.from_partition(_labels(P, groups), proposal_centres(xy, yaw, self.stride),
                                        {"affinity": aff, "dominant_sets": sets})

    def predict(self, xy, yaw, *, T=None, room=None) -> Detection:
        """Groups in one frame (see :meth:`ospace_lib.detection.Detector.predict`).

        Positions may be in any floor frame (only relative positions count); ``room`` is
        accepted for the common interface and unused. ``extras["affinity"]`` holds the
        (P, P) symmetric affinities (1 on the diagonal), ``extras["dominant_sets"]`` the
        peeled sets with their cohesion.
        """
        return super().predict(xy, yaw, T=T, room=room)

    def predict_frames(self, frames, *, T=None) -> list:
        """Each frame's groups as tuples of ids (a :class:`~ospace_lib.Dataset` or a sequence of frames)."""
        T = self._resolve_T(T)
        frames = as_frames(frames)
        sets = self.frame_sets(frames)
        return [labels_to_groups(f.ids, _labels(f.n_people, groups_from_sets(s, self.thresholds_[T])))
                for f, s in zip(frames, sets)]

    # ------------------------------------------------------------------ persistence
    def _state_names(self) -> list[str]:
        return [k for k in self._blank_net().state_dict() if not k.endswith("num_batches_tracked")]

    def save(self, path) -> Path:
        """Write a checkpoint (:mod:`ospace_lib.checkpoint`): the network's state as float32
        arrays, and a manifest with the hyper-parameters, the tuned thresholds and the
        training history."""
        torch = _torch()
        self._fitted()
        state = self.net_.state_dict()
        names = self._state_names()
        arrays = {f"net.{k}": state[k].detach().cpu().numpy().astype(np.float32) for k in names}
        manifest = {"params": self.get_params(), "features": list(FEATURES), "state": names,
                    "thresholds": dict(self.thresholds_), "T": self.T, "history": self.history,
                    "trained_with": {"torch": torch.__version__.split("+")[0]}}
        return write_checkpoint(path, CHECKPOINT_KIND, manifest, arrays)

    @classmethod
    def from_checkpoint(cls, manifest: dict, arrays: dict, path="checkpoint") -> "DanteDetector":
        """The detector of a checkpoint's manifest and arrays (as :func:`read_checkpoint` returns them).

        Refused (:class:`~ospace_lib.checkpoint.CheckpointError`) unless the parameters
        build a network whose every tensor is in the file with its shape, as finite
        float32, and nothing else is; batch-norm variances must be positive and the
        thresholds probabilities.
        """
        torch = _torch()
        require(path, manifest, ("params", "features", "state", "thresholds", "history"))
        det = build_detector(path, cls, manifest["params"])
        if list(manifest["features"]) != list(FEATURES):
            raise CheckpointError(f"{path}: person features {manifest['features']} are not this release's "
                                  f"{list(FEATURES)}")
        thresholds = check_thresholds(path, manifest["thresholds"], T_KEYS)
        net = det._blank_net()
        state = net.state_dict()
        names = det._state_names()
        if list(manifest["state"]) != names or set(arrays) != {f"net.{k}" for k in names}:
            extra = sorted(set(arrays) - {f"net.{k}" for k in names})
            missing = sorted({f"net.{k}" for k in names} - set(arrays))
            raise CheckpointError(f"{path}: the network's tensors do not match its parameters "
                                  f"(extra {extra}, missing {missing})")
        new = {}
        for k in names:
            a = arrays[f"net.{k}"]
            if a.dtype != np.float32 or tuple(a.shape) != tuple(state[k].shape):
                raise CheckpointError(f"{path}: tensor {k!r} is {a.dtype} {list(a.shape)}, the network needs "
                                      f"float32 {list(state[k].shape)}")
            if not np.all(np.isfinite(a)):
                raise CheckpointError(f"{path}: tensor {k!r} has values that are not finite")
            if k.endswith("running_var") and not np.all(a > 0):
                raise CheckpointError(f"{path}: tensor {k!r} (a batch-norm variance) must be positive")
            new[k] = torch.from_numpy(a.copy())
        for k in state:
            if k not in new:          # num_batches_tracked: unused with a momentum
                new[k] = state[k]
        net.load_state_dict(new)
        net.eval()
        det.net_ = net
        det.thresholds_ = thresholds
        det.T = manifest.get("T", "2/3")
        if not isinstance(manifest["history"], dict):
            raise CheckpointError(f"{path}: history must be a mapping, got {type(manifest['history']).__name__}")
        det.history = manifest["history"]
        return det


def _labels(P: int, groups) -> np.ndarray:
    """Partition labels of P people: one label per group, one of their own for everyone else."""
    lab = np.arange(P) + len(groups)
    for k, g in enumerate(groups):
        lab[list(g)] = k
    return lab
