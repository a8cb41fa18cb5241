"""A trained group detector: network + everything needed to turn people into groups.

:class:`GroupDetector` is what training returns and what a checkpoint holds: the
network weights, the x/y normalisation, the room encoder's PCA and the room vectors of
the training room (and its flips), the o-space stride ``D``, the person stride, the
decoding parameters tuned for each T and the grid. It answers the library's detector
contract (:mod:`ospace_lib.detection`): ``predict(xy, yaw)`` on one frame (metres,
radians), ``predict_frames(frames)``, ``det.T`` to switch between the decoders tuned for
T=2/3 and T=1. Load a checkpoint with :func:`ospace_lib.load`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from .augment import FLIPS, flip_name
from .checkpoint import CheckpointError, load_any, peek_kind, register_kind, require, write_checkpoint
from .decode import Decoder
from .detection import T_KEYS, Detection, Detector, as_frames
from .features import MAX_PEOPLE, Normalizer, encode_scenes
from .model import OSpaceNet, RoomEncoder
from .ospace import Grid, scene_offset

__all__ = ["GroupDetector", "CHECKPOINT_KIND", "ROOM_MARGIN", "check_on_grid"]

#: The ``kind`` in a heatmap detector's checkpoint manifest.
CHECKPOINT_KIND = "ospace-heatmap"
#: How far (m) past its grid a detector bound to its training room still takes a person
#: or a room's edge: one cell, so that a slice of the recording whose extent was drawn
#: round its own people, or someone at the edge of the observed floor, passes.
ROOM_MARGIN = 0.5
#: Bounds a checkpoint's manifest must keep (its network's weights, the scene's person
#: slots), checked before anything is built from it: a few bytes of manifest must not
#: allocate gigabytes. The committed anyroom network has about 2.7 million weights.
MAX_WEIGHTS = 100_000_000
MAX_SLOTS = 4096
_ORIGINAL = (False, False)


def _rounded(extent) -> tuple:
    return tuple(round(float(v), 2) for v in extent)


def check_on_grid(grid: Grid, frames, room: str, advice: str, source: str = "") -> None:
    """A ValueError naming the first frame in which someone stands more than
    :data:`ROOM_MARGIN` past ``grid`` (``room`` says what the grid is, ``advice`` what to
    do; ``source``, e.g. the dataset, leads the message)."""
    from .validation import _which

    for f in frames:
        d = grid.beyond(f.xy)
        out = np.flatnonzero(d > ROOM_MARGIN)
        if len(out):
            ids = ", ".join(str(v) for v in np.asarray(f.ids)[out[:5]]) + (", ..." if len(out) > 5 else "")
            where = f"{source}: " if source else ""
            raise ValueError(where + _which(f, f"{len(out)} of {f.n_people} people (id {ids}) stand up to "
                                               f"{d.max():.2f} m outside {room}, {_rounded(grid.extent)}, where the "
                                               f"heatmap has no cells; {advice}"))


@register_kind(CHECKPOINT_KIND)
@dataclass(eq=False)
class GroupDetector(Detector):
    """Detect conversational groups with a trained o-space heatmap network.

    ``decoders`` holds the decoding tuned for each T; :attr:`T` (default ``"2/3"``)
    picks the one in use. A ``config["scene_centred"]`` detector
    (:mod:`ospace_lib.beyond.anyroom`) moves its grid with the people, so it serves
    rooms of any size; otherwise the grid is the training room's.
    """

    CHECKPOINT_KIND = CHECKPOINT_KIND

    net: OSpaceNet
    grid: Grid
    normalizer: Normalizer
    room_encoder: RoomEncoder | None = None
    room_vectors: dict = field(default_factory=dict)
    D: float = 0.7
    stride: float = 0.65
    decoders: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)
    max_people: int = MAX_PEOPLE

    # ------------------------------------------------------------------ T
    def _check_T(self, T: str) -> str:
        if T not in self.decoders:
            raise ValueError(f"no decoder tuned for T={T}; have {sorted(self.decoders)}")
        return T

    @property
    def decoder(self) -> Decoder:
        """The decoder in use: the one tuned for :attr:`T`."""
        return self.decoders[self._check_T(self.T)]

    def use_decoder(self, T: str) -> "GroupDetector":
        """Deprecated: set ``det.T = T`` instead."""
        warnings.warn("GroupDetector.use_decoder(T) is deprecated: set det.T = T", DeprecationWarning, stacklevel=2)
        self.T = T
        return self

    # ------------------------------------------------------------------ prediction
    def _room_vector(self, room=None, flip=_ORIGINAL) -> torch.Tensor:
        if not self.net.config["room_dim"]:
            return torch.zeros((1, 0))
        if room is None:
            v = self.room_vectors[tuple(flip)]
        else:
            if self.room_encoder is None:
                raise ValueError("this detector has no room encoder")
            v = self.room_encoder.transform([room])[0]
        return torch.from_numpy(np.asarray(v, np.float32))[None]

    @property
    def scene_centred(self) -> bool:
        """True for a detector whose grid moves with the scene (:mod:`ospace_lib.beyond.anyroom`)."""
        return bool(self.config.get("scene_centred"))

    def _offsets(self, frames) -> list:
        from .validation import _which

        out = []
        for f in frames:
            try:
                out.append(scene_offset(f.xy, self.grid.extent[2]))
            except ValueError as e:
                raise ValueError(_which(f, str(e))) from None
        return out

    def to_canvas(self, frames) -> list:
        """Frames moved onto the detector's grid (identity unless scene-centred)."""
        if not self.scene_centred:
            return list(frames)
        return [f.replace(xy=f.xy + o, check_units=False) for f, o in zip(frames, self._offsets(frames))]

    def to_canvas_points(self, frames, points) -> list:
        """Per-frame points (P, 2) in room coordinates moved like :meth:`to_canvas`."""
        if not self.scene_centred:
            return list(points)
        return [p + o for p, o in zip(points, self._offsets(frames))]

    def predict_outputs(self, frames: Sequence, room=None, flip=_ORIGINAL, source: str = ""):
        """Heatmaps ``(N, ny, nx)`` on the detector's grid and each frame's learned o-space
        proposals in the frame's own coordinates ((P, 2) arrays, or None for a network
        without a person head)."""
        placed = self.to_canvas(frames)
        self.check_people(placed, source)
        x, m = encode_scenes(placed, self.normalizer, self.max_people, source)
        p = max(1, int(m.sum(1).max())) if len(m) else 1
        r = self._room_vector(room, flip).expand(len(frames), -1)
        with torch.no_grad():
            out, per = self.net.forward_all(torch.from_numpy(x[:, :p]), torch.from_numpy(m[:, :p]), r)
        hms = out.numpy().reshape((len(frames),) + self.grid.shape)
        if per is None:
            return hms, None
        per = per.numpy()
        return hms, [f.xy + per[k, : f.n_people, :2] for k, f in enumerate(frames)]

    def decode_frames(self, frames, hms, props=None, T: str | None = None) -> list:
        """Groups of each frame from outputs of :meth:`predict_outputs`, with the decoder
        tuned for ``T`` (default: the detector's current one)."""
        dec = self.decoders[self._resolve_T(T)]
        placed = self.to_canvas(frames)
        props = [None] * len(frames) if props is None else self.to_canvas_points(frames, props)
        return [dec.groups(h, f, p) for h, f, p in zip(hms, placed, props)]

    def predict_heatmaps(self, frames: Sequence, room=None, flip=_ORIGINAL, source: str = "") -> np.ndarray:
        """Heatmaps ``(N, ny, nx)`` of frames seen in the training room (or ``room``, an image)."""
        return self.predict_outputs(frames, room, flip, source)[0]

    def predict_frames(self, frames, *, T=None, room=None, room_extent=None, source: str = "") -> list:
        """Each frame's groups as tuples of ids (two or more people), in one batch.

        ``room_extent`` (default: the extent of a :class:`~ospace_lib.Dataset` given as
        ``frames``): the frames' room, checked against the training room for a detector
        that is not scene-centred.
        """
        T = self._resolve_T(T)
        if room_extent is None:
            room_extent = getattr(frames, "extent", None)
        frames = as_frames(frames)
        if room_extent is not None:
            self.check_room(room_extent)
        hms, props = self.predict_outputs(frames, room, source=source)
        return self.decode_frames(frames, hms, props, T)

    def check_room(self, extent) -> None:
        """Refuse (a ValueError) frames of a room that reaches more than
        :data:`ROOM_MARGIN` past the training room's grid: a detector that is not
        scene-centred reads positions in its training room's coordinates, and its heatmap
        has no cells beyond them. A room inside the grid passes (a slice of the training
        recording whose extent was drawn round its own people, say). A scene-centred
        detector takes any room."""
        if self.scene_centred:
            return
        from .validation import check_extent

        x0, y0, x1, y1 = check_extent(extent)
        over = float(self.grid.beyond([[x0, y0], [x1, y1]]).max())
        if over > ROOM_MARGIN:
            room = _rounded((x0, y0, x1, y1))
            raise ValueError(f"this detector was trained for the room {_rounded(self.grid.extent)}, not {room}, which "
                             f"reaches {over:.2f} m past it; train one on this room, or use a detector that "
                             "takes any room (ospace_lib.pretrained())")

    def check_people(self, frames, source: str = "") -> None:
        """Refuse (a ValueError that names the frame) anyone who stands more than
        :data:`ROOM_MARGIN` past the grid of a detector bound to its training room: the
        heatmap has no cells there, so their o-space could never be found and they would
        be left alone without a word. A scene-centred detector checks its canvas itself."""
        if not self.scene_centred:
            check_on_grid(self.grid, frames, "the room this detector was trained for",
                          "train one on this room, or use a detector that takes any room (ospace_lib.pretrained())",
                          source)

    def _detect(self, xy, yaw, T, room=None) -> Detection:
        """One frame's groups; ``extras["heatmap"]`` is the (ny, nx) heatmap on the
        detector's grid (for a scene-centred detector, a grid centred on the people).

        Positions are in the training room's coordinates, or any floor frame for a
        scene-centred detector; ``room`` (an (H, W, 3) uint8 overhead map) replaces the
        training room's stored map vector (no CNN runs without it).
        """
        from .datasets import Frame

        # predict checked them; no timestamp, so that a message does not name one the caller never gave
        f = Frame(timestamp=None, ids=np.arange(len(yaw)), xy=xy, yaw=yaw, check_units=False)
        hms, props = self.predict_outputs([f], room)
        hm = hms[0]
        (g,) = self.to_canvas([f])
        p = None if props is None else self.to_canvas_points([f], props)[0]
        lab, centres = self.decoders[T].decode(hm, g.xy, g.yaw, p)
        centres = centres - (g.xy[0] - f.xy[0] if f.n_people else 0.0)  # back to room coordinates
        # decode numbers groups 0..G-1 with their centres (-1 alone); the contract orders them by first member
        return Detection.from_partition(lab, lambda groups: centres[[int(lab[g[0]]) for g in groups]].reshape(-1, 2),
                                        {"heatmap": hm})

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> Path:
        """Write a checkpoint (:mod:`ospace_lib.checkpoint`): the network's weights and the
        room vectors as arrays, everything else in the manifest. A network of more than
        :data:`MAX_WEIGHTS` weights is refused, as loading would refuse it."""
        n = sum(p.numel() for p in self.net.parameters())
        if n > MAX_WEIGHTS:
            raise ValueError(f"{path}: a network of {n:.3g} weights cannot go in a checkpoint, which holds at most "
                             f"{MAX_WEIGHTS:.3g} (a coarser grid, or a smaller hidden layer, makes it smaller)")
        arrays = {f"net/{k}": v.detach().cpu().numpy() for k, v in self.net.state_dict().items()}
        arrays["normalizer/mean"] = np.asarray(self.normalizer.mean, np.float64)
        arrays["normalizer/std"] = np.asarray(self.normalizer.std, np.float64)
        for fl, v in self.room_vectors.items():
            arrays[f"room_vector/{flip_name(fl)}"] = np.asarray(v, np.float32)
        enc = None
        if self.room_encoder is not None:
            s = self.room_encoder.state()
            enc = {k: s[k] for k in ("block", "n_components", "image_size")}
            for k in ("mean", "components", "scale"):
                arrays[f"room_encoder/{k}"] = np.asarray(s[k], np.float64)
        manifest = {
            "net_config": dict(self.net.config, widths=list(self.net.config["widths"])),
            "grid": {"extent": list(self.grid.extent), "cell": self.grid.cell},
            "room_encoder": enc, "D": float(self.D), "stride": float(self.stride),
            "decoders": {T: d.params() for T, d in self.decoders.items()}, "T": self.T,
            "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.config.items()},
            # the training's wall-clock seconds are left out: a retrain writes the same bytes
            "history": {k: v for k, v in self.history.items() if k != "seconds"},
            "max_people": int(self.max_people),
        }
        return write_checkpoint(path, CHECKPOINT_KIND, manifest, arrays)

    @classmethod
    def load(cls, path) -> "GroupDetector":
        """Read a heatmap checkpoint written by :meth:`save` (nothing in it is executed).

        A checkpoint of another detector kind loads too, with a DeprecationWarning: use
        :func:`ospace_lib.load`, which reads every kind.
        """
        if peek_kind(path) != CHECKPOINT_KIND:
            warnings.warn("GroupDetector.load of a non-heatmap checkpoint is deprecated: use ospace_lib.load(path)",
                          DeprecationWarning, stacklevel=2)
            return load_any(path)
        return super().load(path)

    @classmethod
    def from_checkpoint(cls, m: dict, arrays: dict, path="checkpoint") -> "GroupDetector":
        """The detector of a checkpoint's manifest and arrays (as :func:`read_checkpoint` returns them)."""
        require(path, m, ("net_config", "grid", "room_encoder", "D", "stride", "decoders", "config", "history",
                          "max_people"))
        known = {"normalizer/mean", "normalizer/std", *(f"room_vector/{flip_name(fl)}" for fl in FLIPS),
                 *(f"room_encoder/{k}" for k in ("mean", "components", "scale"))}
        unknown = sorted(k for k in arrays if k not in known and not k.startswith("net/"))
        if unknown:
            raise CheckpointError(f"{path}: arrays {unknown} are not part of a heatmap detector")
        for k, a in arrays.items():
            if a.dtype.kind != "f":     # weights, normalisation, room vectors: all real numbers
                raise CheckpointError(f"{path}: array {k!r} is {a.dtype.name}; a heatmap checkpoint holds floats")
            if not np.all(np.isfinite(a)):
                raise CheckpointError(f"{path}: array {k!r} has values that are not finite")
        for k in ("normalizer/mean", "normalizer/std"):
            if k in arrays and arrays[k].shape != (2,):
                raise CheckpointError(f"{path}: array {k!r} must hold one number for x and one for y, "
                                      f"got shape {arrays[k].shape}")
        if "normalizer/std" in arrays and not np.all(arrays["normalizer/std"] > 0):
            raise CheckpointError(f"{path}: array 'normalizer/std' must be positive (it divides the inputs)")
        mp = m["max_people"]
        if isinstance(mp, bool) or not isinstance(mp, int) or not 1 <= mp <= MAX_SLOTS:
            raise CheckpointError(f"{path}: max_people must be a whole number from 1 to {MAX_SLOTS}, got {mp!r}")
        nc = m["net_config"]
        if isinstance(nc, dict):      # bounded before the network is built: a manifest must not allocate gigabytes
            sizes = [nc.get("n_cells"), nc.get("hidden"), nc.get("room_dim", 0),
                     *(nc.get("widths") if isinstance(nc.get("widths"), list) else [None])]
            if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in sizes):
                raise CheckpointError(f"{path}: net_config's n_cells, hidden, room_dim and widths must be whole "
                                      f"numbers, got {nc!r}")
            n_cells, hidden, room_dim, *widths = sizes
            layers = [nc.get("in_features", 18) if isinstance(nc.get("in_features"), int) else 0, *widths]
            weights = (sum(a * b for a, b in zip(layers, layers[1:])) + (layers[-1] + room_dim) * hidden
                       + hidden * n_cells)
            if weights > MAX_WEIGHTS:
                raise CheckpointError(f"{path}: net_config describes a network of about {weights:.3g} weights, more "
                                      f"than a checkpoint may ({MAX_WEIGHTS:.3g}); got {nc!r}")
        for k in ("D", "stride"):
            v = m[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < float("inf"):
                raise CheckpointError(f"{path}: {k} must be a positive number of metres, got {v!r}")
        for k in ("config", "history", "net_config", "grid", "decoders"):
            if not isinstance(m[k], dict):
                raise CheckpointError(f"{path}: {k} must be a mapping, got {type(m[k]).__name__}")
        try:
            nc = dict(nc)
            with torch.random.fork_rng(devices=[]):   # its weights are the file's: leave torch's random stream alone
                net = OSpaceNet(**{**nc, "widths": tuple(nc["widths"])})
            state = {k[4:]: torch.from_numpy(np.array(v)) for k, v in arrays.items() if k.startswith("net/")}
            net.load_state_dict(state, strict=True)
            net.eval()
            grid = Grid(tuple(m["grid"]["extent"]), m["grid"]["cell"])
            if grid.n_cells != nc["n_cells"]:
                raise ValueError(f"the grid {m['grid']} has {grid.n_cells} cells, the network's heatmap "
                                 f"{nc['n_cells']}")
            enc = None
            if m["room_encoder"] is not None:
                enc = RoomEncoder.from_state({**m["room_encoder"], **{k: arrays[f"room_encoder/{k}"]
                                                                       for k in ("mean", "components", "scale")}})
            vecs = {fl: arrays[f"room_vector/{flip_name(fl)}"] for fl in FLIPS
                    if f"room_vector/{flip_name(fl)}" in arrays}
            norm = Normalizer(mean=arrays["normalizer/mean"], std=arrays["normalizer/std"])
            decoders = {T: Decoder(grid=grid, **p) for T, p in m["decoders"].items()}
        except (KeyError, TypeError, ValueError, RuntimeError) as e:
            why = " ".join(str(e).split())     # torch's state-dict messages span lines; an error is one
            raise CheckpointError(f"{path}: not a consistent heatmap checkpoint ({type(e).__name__}: {why})") from None
        if not decoders or not set(decoders) <= set(T_KEYS):
            raise CheckpointError(f"{path}: decoders must be tuned for some of {T_KEYS}, got {sorted(decoders)}")
        det = cls(net=net, grid=grid, normalizer=norm, room_encoder=enc, room_vectors=vecs, D=m["D"],
                  stride=m["stride"], decoders=decoders, config=m["config"], history=m["history"],
                  max_people=m["max_people"])
        det.T = m.get("T", "2/3")
        return det

    @classmethod
    def pretrained(cls, kind: str = "affinity"):
        """Deprecated: ``ospace_lib.pretrained("affinity")`` or ``ospace_lib.pretrained("anyroom")``,
        which this returns (an :class:`~ospace_lib.AffinityDetector` or a heatmap detector);
        ``"heatmap"`` is the old name of ``"anyroom"``."""
        if kind not in ("affinity", "anyroom", "heatmap"):
            raise ValueError(f"kind must be one of ['affinity', 'anyroom'], got {kind!r}")
        name = "affinity" if kind == "affinity" else "anyroom"
        warnings.warn(f"GroupDetector.pretrained() is deprecated: use ospace_lib.pretrained({name!r})",
                      DeprecationWarning, stacklevel=2)
        from .registry import pretrained

        return pretrained(name)
