"""Beyond the paper: one detector for rooms of any size, trained on every dataset at once.

The paper's grid is the room: a 5 m x 6 m room gives 10 x 12 cells and a network that
knows only that room. Here the grid *moves with the scene*: a square canvas (16 m, 32 x 32
cells of 0.5 m) is centred on the middle of the people's bounding box, so any room whose
crowd fits in 16 m -- Cocktail Party, Coffee Break, SALSA, a robot's living room -- uses
the same network. We chose this over the paper's suggestion (padding every room onto a
canvas as large as the largest room) because the o-spaces depend on where people stand
relative to each other, not on where the room's corner is: centring on the people keeps
the input distribution the same across rooms, and needs no room extent at prediction
time, which a robot often does not have.

Because nothing ties the canvas to a room's axes, training draws a fresh random rotation,
reflection, shift and jitter of every scene each epoch (the flips of the paper are a
special case). The network also gets the per-person head of
:class:`~ospace_lib.model.OSpaceNet` (each person's offset to their o-space and whether
they are in a group), whose proposals replace the fixed stride when decoding.
Room maps are not used: with one map per dataset, the room vector can only name the
dataset (see notebook 06), and rotated scenes would need rotated maps.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np
import torch

from ..detector import GroupDetector
from ..features import MAX_PEOPLE, N_BUCKETS, Normalizer
from ..model import OSpaceNet
from ..ospace import Grid, fit_stride, scene_offset
from ..train import EarlyStopping, _person_loss, seeded, train_epochs, tune_decoders

__all__ = ["AnyRoomConfig", "fit_anyroom", "CANVAS"]

#: Side of the square canvas (metres).
CANVAS = 16.0


@dataclass
class AnyRoomConfig:
    """Hyper-parameters of :func:`fit_anyroom`.

    ``rotate``/``reflect``: random rotation and reflection of every scene each epoch;
    ``shift``: uniform random shift up to this many metres; ``jitter_xy`` (m) and
    ``jitter_yaw`` (rad): Gaussian noise on positions and orientations.
    """

    canvas: float = CANVAS
    cell: float = 0.5
    epochs: int = 70
    batch_size: int = 64
    lr: float = 1e-3
    patience: int = 20
    seed: int = 0
    D: float = 0.7
    sigma: float = 0.5
    widths: tuple = (64, 128, 256, 1024)
    hidden: int = 1024
    person_head: bool = True
    person_weight: float = 0.05
    rotate: bool = True
    reflect: bool = True
    shift: float = 1.0
    jitter_xy: float = 0.05
    jitter_yaw: float = 0.1
    max_people: int = MAX_PEOPLE


def _pack(frames, max_people, source=""):
    """Padded arrays of positions, yaw, mask and group index (-1: not in a group)."""
    from ..features import SlotError
    from ..validation import _which

    n = len(frames)
    p = max(1, max(f.n_people for f in frames))
    if p > max_people:
        k = next(i for i, f in enumerate(frames) if f.n_people > max_people)
        raise SlotError(f"{source}: " + _which(frames[k], f"{frames[k].n_people} people, "
                                                          f"more than the {max_people} slots; run it on each "
                                                          "neighbourhood (ospace_lib.neighbourhoods."
                                                          "predict_by_neighbourhood), or use the pair detector "
                                                          "(ospace_lib.pretrained()), which takes crowds"))
    xy = np.zeros((n, p, 2), np.float32)
    yaw = np.zeros((n, p), np.float32)
    mask = np.zeros((n, p), bool)
    gid = np.full((n, p), -1, np.int64)
    for k, f in enumerate(frames):
        xy[k, : f.n_people] = f.xy + scene_offset(f.xy, CANVAS)
        yaw[k, : f.n_people] = f.yaw
        mask[k, : f.n_people] = True
        pos = {int(i): j for j, i in enumerate(f.ids)}
        for g, members in enumerate(f.conversational_groups):
            for m in members:
                if m in pos:
                    gid[k, pos[m]] = g
    return [torch.from_numpy(a) for a in (xy, yaw, mask, gid)]


def _targets(xy, yaw, mask, gid, grid_xy, D, sigma):
    """Heatmaps (B, cells) and per-person offsets / grouped flags from packed scenes."""
    u = torch.stack([torch.cos(yaw), torch.sin(yaw)], -1)
    pts = xy + D * u
    g_max = int(gid.max().item()) + 1 if gid.numel() else 0
    b, p = yaw.shape
    if g_max == 0:
        return torch.zeros(b, grid_xy.shape[0]), torch.zeros(b, p, 2), torch.zeros(b, p)
    onehot = (gid[..., None] == torch.arange(g_max)).float()  # (B, P, G)
    cnt = onehot.sum(1)  # (B, G)
    centres = (onehot.transpose(1, 2) @ pts) / cnt.clamp(min=1)[..., None]  # (B, G, 2)
    d2 = ((grid_xy[None, :, None, :] - centres[:, None]) ** 2).sum(-1)  # (B, cells, G)
    g = torch.exp(-d2 / (2 * sigma**2)) * (cnt[:, None, :] > 0)
    hm = g.max(-1).values
    grouped = (gid >= 0).float()
    mine = (onehot[..., None] * centres[:, None]).sum(2)  # (B, P, 2) own group's centre
    off = (mine - xy) * grouped[..., None]
    return hm, off, grouped


def _features(xy, yaw, mask, norm_mean, norm_std):
    width = 2 * np.pi / N_BUCKETS
    b = torch.remainder(torch.floor(yaw / width + 0.5), N_BUCKETS).long()
    oh = torch.nn.functional.one_hot(b, N_BUCKETS).float()
    z = (xy - norm_mean) / norm_std
    x = torch.cat([z, oh], -1) * mask[..., None]
    return x


def _augment(xy, yaw, mask, cfg, gen, canvas_centre):
    """Random rotation, reflection, shift and jitter about the canvas centre."""
    b = xy.shape[0]
    th = torch.rand(b, generator=gen) * 2 * np.pi if cfg.rotate else torch.zeros(b)
    c, s = torch.cos(th), torch.sin(th)
    rel = xy - canvas_centre
    if cfg.reflect:
        flip = torch.rand(b, generator=gen) < 0.5
        rel = torch.where(flip[:, None, None], rel * torch.tensor([-1.0, 1.0]), rel)
        yaw = torch.where(flip[:, None], np.pi - yaw, yaw)
    rx = c[:, None] * rel[..., 0] - s[:, None] * rel[..., 1]
    ry = s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]
    shift = (torch.rand(b, 1, 2, generator=gen) * 2 - 1) * cfg.shift
    xy2 = torch.stack([rx, ry], -1) + canvas_centre + shift
    xy2 = xy2 + torch.randn(xy2.shape, generator=gen) * cfg.jitter_xy
    yaw2 = yaw + th[:, None] + torch.randn(yaw.shape, generator=gen) * cfg.jitter_yaw
    return xy2 * mask[..., None], yaw2 * mask


def fit_anyroom(train_frames: Sequence, val_frames: Sequence, config: AnyRoomConfig | None = None,
                progress: bool = True, tune_frames: Sequence | None = None) -> GroupDetector:
    """Train the scene-centred detector on frames from any rooms.

    ``val_frames`` drive early stopping; decoding is tuned on ``tune_frames`` (default:
    the validation frames).
    """
    cfg = config or AnyRoomConfig()
    with seeded(cfg.seed):   # the caller's random streams and torch settings are left as they were
        t0 = time.time()
        grid = Grid((0.0, 0.0, cfg.canvas, cfg.canvas), cfg.cell)
        grid_xy = torch.from_numpy(grid.centres().reshape(-1, 2).astype(np.float32))
        centre = torch.tensor([cfg.canvas / 2, cfg.canvas / 2])
        # a fixed normalisation: metres from the canvas centre, over 4 (no room-specific fit)
        norm = Normalizer(mean=np.array([cfg.canvas / 2] * 2), std=np.array([4.0, 4.0]))
        nm, ns = torch.tensor(norm.mean, dtype=torch.float32), torch.tensor(norm.std, dtype=torch.float32)

        tr = _pack(list(train_frames), cfg.max_people, "training frames")
        va = _pack(list(val_frames), cfg.max_people, "validation frames")
        va_hm, _, _ = _targets(*va, grid_xy, cfg.D, cfg.sigma)
        va_x = _features(va[0], va[1], va[2], nm, ns)

        net = OSpaceNet(grid.n_cells, 0, cfg.widths, cfg.hidden, 0.0, person_head=cfg.person_head)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, foreach=True)
        gen = torch.Generator().manual_seed(cfg.seed)
        n = tr[0].shape[0]

        def batches():
            # each epoch: a fresh rotation, reflection, shift and jitter of every scene
            xy, yaw = _augment(tr[0], tr[1], tr[2], cfg, gen, centre)
            hm, off, grp = _targets(xy, yaw, tr[2], tr[3], grid_xy, cfg.D, cfg.sigma)
            x = _features(xy, yaw, tr[2], nm, ns)
            perm = torch.randperm(n, generator=gen)
            for s in range(0, n, cfg.batch_size):
                b = perm[s:s + cfg.batch_size]
                out, per = net.forward_all(x[b], tr[2][b])
                loss = ((out - hm[b]) ** 2).mean()
                if per is not None:
                    loss = loss + cfg.person_weight * _person_loss(per, off[b], grp[b], tr[2][b])
                yield loss, len(b)

        def val_loss():
            return float(((net(va_x, va[2]) - va_hm) ** 2).mean())

        history = train_epochs(net, opt, cfg.epochs, batches, val_loss, EarlyStopping(cfg.patience, 1e-7),
                               "train any-room", progress)
        stride = fit_stride(train_frames, cfg.D)
        det = GroupDetector(net=net, grid=grid, normalizer=norm, D=cfg.D, stride=stride,
                            config={**asdict(cfg), "scene_centred": True}, history=history,
                            max_people=cfg.max_people)
        tuned = tune_decoders(det, val_frames if tune_frames is None else tune_frames)
        det.history.update({"best_epoch": int(np.argmin(history["val_loss"])), "val_f1_tuned": tuned,
                            "seconds": time.time() - t0})
        return det
