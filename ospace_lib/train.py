"""Training the o-space network: flips, optional per-example weights, early stopping, tuning.

:func:`fit` takes training and validation frames of one room and returns a
:class:`~ospace_lib.detector.GroupDetector` that holds everything prediction needs
(weights, normalisation, PCA, stride, tuned decoding parameters, grid).
"""

from __future__ import annotations

import contextlib
import copy
import time
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np
import torch

from .augment import FLIPS, flip_array, flip_frame
from .decode import tune
from .detector import GroupDetector, check_on_grid
from .features import MAX_PEOPLE, Normalizer, encode_scenes
from .model import OSpaceNet, RoomEncoder
from .ospace import Grid, fit_stride, frame_heatmap, person_targets

__all__ = ["TrainConfig", "example_weights", "weighted_heatmap_loss", "flipped_examples", "fit", "train_epochs", "set_seed", "seeded",
           "EarlyStopping", "tune_decoders"]


@dataclass
class TrainConfig:
    """Hyper-parameters of :func:`fit` (defaults: the command line's).

    ``D`` is the stride used to build the ground-truth o-spaces (metres; default the
    dataset's published GCFF stride, else 0.7). ``sigma`` is the heatmap's Gaussian width.
    """

    epochs: int = 150
    batch_size: int = 32
    lr: float = 1e-3
    weight_decay: float = 0.0
    patience: int = 20
    seed: int = 0
    weighted: bool = False
    sigma: float = 0.5
    cell: float = 0.5
    D: float = 0.7
    widths: tuple = (64, 128, 256, 1024)
    hidden: int = 1024
    dropout: float = 0.0
    max_people: int = MAX_PEOPLE
    flips: bool = True
    use_room: bool = True
    tune_T: str = "2/3"
    person_head: bool = False
    person_weight: float = 0.05


def set_seed(seed: int) -> None:
    """Seed NumPy and torch, and make torch deterministic (for good: :func:`seeded` puts
    them back afterwards)."""
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)


@contextlib.contextmanager
def seeded(seed: int):
    """:func:`set_seed` inside the block; NumPy's and torch's global random streams and
    torch's deterministic mode are as they were after it (no hidden global state)."""
    np_state = np.random.get_state()
    deterministic = torch.are_deterministic_algorithms_enabled()
    warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    with torch.random.fork_rng(devices=[]):
        set_seed(seed)
        try:
            yield
        finally:
            np.random.set_state(np_state)
            torch.use_deterministic_algorithms(deterministic, warn_only=warn_only)


def example_weights(frames: Sequence) -> np.ndarray:
    """Weights so that single-group and multi-group frames contribute equally (mean 1).

    Frames with more than one conversational group weigh ``N / (2 * n_multi)``, the others
    ``N / (2 * n_single)``. With only one kind present, every weight is 1.
    """
    multi = np.array([len(f.conversational_groups) > 1 for f in frames])
    n, m = len(multi), int(multi.sum())
    if m == 0 or m == n:
        return np.ones(n, dtype=np.float32)
    return np.where(multi, n / (2 * m), n / (2 * (n - m))).astype(np.float32)


def flipped_examples(frames, extent, grid, D, sigma, flips):
    """Flipped copies of the frames (flip index per copy) and their target heatmaps."""
    out, idx, targets = [], [], []
    for k, flip in enumerate(flips):
        for f in frames:
            g = flip_frame(f, extent, flip) if any(flip) else f
            out.append(g)
            idx.append(k)
            targets.append(frame_heatmap(g, grid, D, sigma).reshape(-1))
    return out, np.asarray(idx), np.asarray(targets, dtype=np.float32)


def _person_arrays(frames, D, p_max):
    """Offsets (N, p_max, 2) to each person's o-space and in-a-group flags (N, p_max)."""
    off = np.zeros((len(frames), p_max, 2), np.float32)
    grp = np.zeros((len(frames), p_max), np.float32)
    for k, f in enumerate(frames):
        o, g = person_targets(f, D)
        off[k, : f.n_people], grp[k, : f.n_people] = o, g
    return off, grp


def weighted_heatmap_loss(out, target, weights):
    """The loss :func:`fit` minimises: each example's mean squared error over its heatmap's
    cells, averaged over the batch with ``weights`` (:func:`example_weights`; only their
    ratios matter). Tensors ``(B, cells)``, ``(B, cells)`` and ``(B,)``; a 0-d tensor."""
    return (((out - target) ** 2).mean(dim=1) * weights).sum() / weights.sum()


def _person_loss(per, off, grp, mask):
    """Squared offset error over grouped people + cross-entropy of being grouped, over real slots."""
    m = mask.float()
    sq = ((per[..., :2] - off) ** 2).sum(-1)
    off_loss = (sq * grp * m).sum() / (grp * m).sum().clamp(min=1)
    bce = torch.nn.functional.binary_cross_entropy_with_logits(per[..., 2], grp, reduction="none")
    return off_loss + (bce * m).sum() / m.sum().clamp(min=1)


class EarlyStopping:
    """Keep the weights of the epoch with the lowest validation loss; stop after ``patience``
    epochs without an improvement of more than ``min_delta``."""

    def __init__(self, patience: int, min_delta: float = 1e-6):
        self.patience, self.min_delta = patience, min_delta
        self.best, self.best_loss, self.since = None, float("inf"), 0

    def step(self, net, val_loss: float) -> bool:
        """Record one epoch; True when training should stop."""
        if val_loss < self.best_loss - self.min_delta:
            self.best, self.best_loss, self.since = copy.deepcopy(net.state_dict()), val_loss, 0
            return False
        self.since += 1
        return self.since >= self.patience

    def restore(self, net) -> None:
        if self.best is not None:
            net.load_state_dict(self.best)
        net.eval()


def train_epochs(net, opt, epochs: int, batches, val_loss, stopper: EarlyStopping, desc: str = "train",
                 progress: bool = True) -> dict:
    """The one epoch loop of every heatmap trainer (:func:`fit`, :func:`~ospace_lib.beyond.anyroom.fit_anyroom`).

    Parameters
    ----------
    net : torch.nn.Module
    opt : torch.optim.Optimizer
    epochs : int
        At most this many epochs.
    batches : callable
        ``batches()`` yields ``(loss, batch_size)`` for each minibatch of one epoch (it
        draws that epoch's shuffle and augmentation); the loop steps the optimiser.
    val_loss : callable
        ``val_loss()`` (called under ``torch.no_grad`` with the net in eval mode) returns
        the validation loss that drives ``stopper``.
    stopper : EarlyStopping
        Keeps the best weights; they are restored at the end.

    Returns
    -------
    dict
        ``{"train_loss": [...], "val_loss": [...]}``, one value an epoch.
    """
    from tqdm import tqdm  # not tqdm.auto: it warns on stderr in kernels without ipywidgets

    history = {"train_loss": [], "val_loss": []}
    bar = tqdm(range(epochs), desc=desc, unit="epoch", disable=not progress, leave=False)
    for _ in bar:
        net.train()
        total, n = 0.0, 0
        for loss, size in batches():
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * size
            n += size
        net.eval()
        with torch.no_grad():
            vl = val_loss()
        history["train_loss"].append(total / n)
        history["val_loss"].append(vl)
        bar.set_postfix(train=f"{total / n:.4f}", val=f"{vl:.4f}")
        if stopper.step(net, vl):
            break
    stopper.restore(net)
    return history


def tune_decoders(det: GroupDetector, frames: Sequence, use_T: str = "2/3") -> dict:
    """Tune a decoder for each T on ``frames`` (validation), keep ``use_T``'s as the
    detector's; returns the tuned F1 of each."""
    frames = list(frames)
    hms, props = det.predict_outputs(frames)
    placed = det.to_canvas(frames)
    props = None if props is None else det.to_canvas_points(frames, props)
    tuned = {}
    for T in ("2/3", "1"):
        det.decoders[T], info = tune(list(hms), placed, det.grid, det.stride, T=T, proposals=props)
        tuned[T] = info["best_f1"]
    det.T = use_T
    return tuned


def fit(train_frames: Sequence, val_frames: Sequence, extent, room_image=None, config: TrainConfig | None = None,
        progress: bool = True, source: str = "") -> GroupDetector:
    """Train on ``train_frames`` (flipped four ways), stop early on ``val_frames``, tune decoding.

    Parameters
    ----------
    train_frames, val_frames : sequences of annotated Frame
        Validation frames are used unflipped, as they will be scored.
    extent : tuple
        The room's floor rectangle (metres); the heatmap grid covers it.
    room_image : ndarray (H, W, 3) uint8, optional
        The overhead map of the room (row 0 at the smallest y). None, or
        ``config.use_room=False``: no room features.
    """
    from .detection import as_frames
    from .validation import check_annotated

    train_frames = check_annotated(as_frames(train_frames), "cannot train on it")
    val_frames = check_annotated(as_frames(val_frames), "the validation frames choose the epoch and the decoding")
    if not train_frames:
        raise ValueError("no training frames")
    if not val_frames:
        raise ValueError("no validation frames: they choose the epoch and tune the decoding")
    cfg = config or TrainConfig()
    with seeded(cfg.seed):   # the caller's random streams and torch settings are left as they were
        t0 = time.time()
        grid = Grid(tuple(extent), cfg.cell)
        for frames, what in ((train_frames, "training"), (val_frames, "validation")):
            check_on_grid(grid, frames, "the extent given for training",
                          f"the {what} frames must stand in the room; give an extent that holds everyone "
                          "(ospace_lib.ospace.extent_holding)", source)
        flips = FLIPS if cfg.flips else FLIPS[:1]
        normalizer = Normalizer().fit([flip_frame(f, extent, fl) for fl in flips for f in train_frames])

        use_room = cfg.use_room and room_image is not None
        room_enc, room_vecs = None, np.zeros((len(flips), 0), np.float32)
        if use_room:
            imgs = [flip_array(room_image, fl) for fl in flips]
            room_enc = RoomEncoder().fit(imgs)
            room_vecs = room_enc.transform(imgs)

        tr_frames, tr_flip, tr_y = flipped_examples(train_frames, extent, grid, cfg.D, cfg.sigma, flips)
        va_frames, va_flip, va_y = flipped_examples(val_frames, extent, grid, cfg.D, cfg.sigma, FLIPS[:1])
        tr_x, tr_m = encode_scenes(tr_frames, normalizer, cfg.max_people, source)
        va_x, va_m = encode_scenes(va_frames, normalizer, cfg.max_people, source)
        w = example_weights(tr_frames) if cfg.weighted else np.ones(len(tr_frames), np.float32)

        # Only as many slots as the most crowded frame: the masked max makes the rest inert.
        p_max = max(1, int(max(tr_m.sum(1).max(), va_m.sum(1).max() if len(va_m) else 0)))
        T = lambda a: torch.from_numpy(np.ascontiguousarray(a))
        tr_off, tr_grp = _person_arrays(tr_frames, cfg.D, p_max)
        tr = [T(tr_x[:, :p_max]), T(tr_m[:, :p_max]), T(room_vecs[tr_flip]), T(tr_y), T(w), T(tr_off), T(tr_grp)]
        va = [T(va_x[:, :p_max]), T(va_m[:, :p_max]), T(room_vecs[va_flip]), T(va_y)]

        net = OSpaceNet(grid.n_cells, room_vecs.shape[1], cfg.widths, cfg.hidden, cfg.dropout,
                        person_head=cfg.person_head)
        # foreach: the update over all tensors at once; faster on the CPU than the default loop, same numbers
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, foreach=True)
        gen = torch.Generator().manual_seed(cfg.seed)

        def batches():
            perm = torch.randperm(len(tr[0]), generator=gen)
            for s in range(0, len(perm), cfg.batch_size):
                b = perm[s:s + cfg.batch_size]
                x, m, r, y, wb, off, grp = (t[b] for t in tr)
                out, per = net.forward_all(x, m, r)
                loss = weighted_heatmap_loss(out, y, wb)
                if per is not None:
                    loss = loss + cfg.person_weight * _person_loss(per, off, grp, m)
                yield loss, len(b)

        def val_loss():
            return float(((net(*va[:3]) - va[3]) ** 2).mean()) if len(va[0]) else float("nan")

        history = train_epochs(net, opt, cfg.epochs, batches, val_loss, EarlyStopping(cfg.patience, 1e-6),
                               "train", progress)

        stride = fit_stride(train_frames, cfg.D)
        det = GroupDetector(net=net, grid=grid, normalizer=normalizer, room_encoder=room_enc,
                            room_vectors={fl: v for fl, v in zip(flips, room_vecs)}, D=cfg.D, stride=stride,
                            config=asdict(cfg), history=history, max_people=cfg.max_people)
        # Decoding tuned on validation for each threshold T; predictions use ``tune_T``'s.
        tuned_f1 = tune_decoders(det, val_frames, cfg.tune_T)
        det.history.update({"best_epoch": int(np.argmin(history["val_loss"])), "val_f1_tuned": tuned_f1,
                            "seconds": time.time() - t0})
        return det
