"""A trained group detector: network + everything needed to turn people into groups.

:class:`GroupDetector` is what training returns and what a checkpoint holds: the
network weights, the x/y normalisation, the room encoder's PCA and the room vectors of
the training room (and its flips), the o-space stride ``D``, the person stride, the
tuned decoding parameters and the grid. Load one with :meth:`GroupDetector.load` and call
:meth:`GroupDetector.predict` on one frame (metres, radians).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from .decode import Decoder
from .groups import labels_to_groups
from .features import MAX_PEOPLE, Normalizer, encode_scenes
from .model import OSpaceNet, RoomEncoder
from .ospace import Grid

__all__ = ["GroupDetector", "CHECKPOINT_VERSION"]

CHECKPOINT_VERSION = 1
_ORIGINAL = (False, False)


def _to_torch(x):
    if isinstance(x, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(x))
    if isinstance(x, dict):
        return {k: _to_torch(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return type(x)(_to_torch(v) for v in x)
    return x


def _to_numpy(x):
    if isinstance(x, torch.Tensor):
        return x.numpy()
    if isinstance(x, dict):
        return {k: _to_numpy(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_to_numpy(v) for v in x]
    return x


@dataclass(eq=False)
class GroupDetector:
    """Detect conversational groups in one room with a trained o-space network."""

    net: OSpaceNet
    grid: Grid
    normalizer: Normalizer
    room_encoder: RoomEncoder | None = None
    room_vectors: dict = field(default_factory=dict)
    D: float = 0.7
    stride: float = 0.65
    decoder: Decoder | None = None
    decoders: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)
    max_people: int = MAX_PEOPLE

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
        """True for a detector whose grid moves with the scene (:mod:`ospace_lib.anyroom`)."""
        return bool(self.config.get("scene_centred"))

    def _offsets(self, frames) -> list:
        from .ospace import scene_offset

        return [scene_offset(f.xy, self.grid.extent[2]) for f in frames]

    def to_canvas(self, frames) -> list:
        """Frames moved onto the detector's grid (identity unless scene-centred)."""
        if not self.scene_centred:
            return list(frames)
        return [f.replace(xy=f.xy + o) for f, o in zip(frames, self._offsets(frames))]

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
        dec = self.decoder if T is None else self.decoders[T]
        placed = self.to_canvas(frames)
        props = [None] * len(frames) if props is None else self.to_canvas_points(frames, props)
        return [dec.groups(h, f, p) for h, f, p in zip(hms, placed, props)]

    def predict_heatmaps(self, frames: Sequence, room=None, flip=_ORIGINAL, source: str = "") -> np.ndarray:
        """Heatmaps ``(N, ny, nx)`` of frames seen in the training room (or ``room``, an image)."""
        return self.predict_outputs(frames, room, flip, source)[0]

    def use_decoder(self, T: str) -> "GroupDetector":
        """Decode with the parameters tuned for F1 at ``T`` ("2/3" or "1")."""
        if T not in self.decoders:
            raise ValueError(f"no decoder tuned for T={T}; have {sorted(self.decoders)}")
        self.decoder = self.decoders[T]
        return self

    def predict_frames(self, frames: Sequence, room=None, room_extent=None, source: str = "") -> list:
        """Groups (tuples of ids, two or more people) of each frame."""
        if (room_extent is not None and not self.scene_centred
                and tuple(map(float, room_extent)) != self.grid.extent):
            raise ValueError(f"this detector was trained for the room {self.grid.extent}, not {tuple(room_extent)}")
        hms, props = self.predict_outputs(frames, room, source=source)
        return self.decode_frames(frames, hms, props)

    def predict(self, xy, yaw, room=None) -> dict:
        """Groups in one frame.

        Parameters
        ----------
        xy : array (P, 2)
            Floor positions in metres, in the room the detector was trained for.
        yaw : array (P,)
            Orientations in radians.
        room : ndarray (H, W, 3) uint8, optional
            An overhead map of the room; default: the training room's own map vector
            (stored in the checkpoint, so no CNN runs). Scene-centred detectors
            (:mod:`ospace_lib.anyroom`) use no room map: positions may be in any floor
            frame, the grid is centred on the people.

        Returns
        -------
        dict with ``labels`` (P,) ints (-1 alone), ``groups`` (lists of person indices
        0..P-1, two or more each), ``centres`` (G, 2) o-space centres in metres, one per
        group, and ``heatmap`` (ny, nx).
        """
        from .datasets import Frame

        f = Frame(timestamp=0, ids=np.arange(np.size(yaw)), xy=xy, yaw=yaw)  # checks xy and yaw first
        hms, props = self.predict_outputs([f], room)
        hm = hms[0]
        (g,) = self.to_canvas([f])
        p = None if props is None else self.to_canvas_points([f], props)[0]
        lab, centres = self.decoder.decode(hm, g.xy, g.yaw, p)
        centres = centres - (g.xy[0] - f.xy[0] if f.n_people else 0.0)  # back to room coordinates
        groups = [list(g) for g in labels_to_groups(np.arange(f.n_people), lab)]
        # centres in the order of the groups
        order = [int(lab[g[0]]) for g in groups]
        return {"labels": lab, "groups": groups, "centres": centres[order].reshape(-1, 2), "heatmap": hm}

    # ------------------------------------------------------------------ persistence
    def state(self) -> dict:
        return {
            "version": CHECKPOINT_VERSION,
            "net_config": dict(self.net.config, widths=list(self.net.config["widths"])),
            "net": self.net.state_dict(),
            "grid": {"extent": list(self.grid.extent), "cell": self.grid.cell},
            "normalizer": self.normalizer.state(),
            "room_encoder": None if self.room_encoder is None else _to_torch(self.room_encoder.state()),
            "room_vectors": [[list(k), torch.from_numpy(np.asarray(v, np.float32))] for k, v in self.room_vectors.items()],
            "D": float(self.D),
            "stride": float(self.stride),
            "decoder": None if self.decoder is None else self.decoder.params(),
            "decoders": {T: d.params() for T, d in self.decoders.items()},
            "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.config.items()},
            "history": self.history,
            "max_people": self.max_people,
        }

    def save(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save(self.state(), path)
        return path

    @classmethod
    def pretrained(cls, kind: str = "affinity"):
        """A committed detector, trained on the training parts of Cocktail Party, Coffee
        Break and SALSA; ``make reproduce`` rebuilds both.

        Parameters
        ----------
        kind : {"affinity", "heatmap"}
            ``"affinity"`` (default): the detector put forward, learned pair affinities
            (:class:`ospace_lib.affinity.AffinityDetector`, ``pretrained/affinity.pkl``;
            also ``python -m ospace_lib pretrain``). ``"heatmap"``: the scene-centred
            o-space heatmap for rooms of any size (:mod:`ospace_lib.anyroom`,
            ``pretrained/anyroom.pt``).
        """
        if kind not in ("affinity", "heatmap"):
            raise ValueError(f"kind must be one of ['affinity', 'heatmap'], got {kind!r}")
        if kind == "affinity":
            from .beyond.affinity import AffinityDetector

            return AffinityDetector.pretrained()
        from .beyond.anyroom import PRETRAINED_PATH

        if not PRETRAINED_PATH.is_file():
            raise FileNotFoundError(f"{PRETRAINED_PATH.name}: no pretrained checkpoint in this installation; "
                                    "run `make reproduce`")
        return cls.load(PRETRAINED_PATH)

    @classmethod
    def load(cls, path) -> "GroupDetector":
        """Load a checkpoint written by :meth:`save` (clear ValueError if it is not one).

        A checkpoint of :class:`ospace_lib.affinity.AffinityDetector` (the pair-affinity
        detector ``make reproduce`` puts forward) loads too and is returned as that class,
        which answers :meth:`predict` with the same contract.
        """
        from .beyond.affinity import AffinityDetector, read_checkpoint

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: checkpoint not found")
        state = read_checkpoint(path)
        if state is not None:
            return AffinityDetector.from_state(state)
        try:
            s = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as e:
            raise ValueError(f"{path}: not an ospace checkpoint ({type(e).__name__}: {e})") from None
        if not isinstance(s, dict) or s.get("version") != CHECKPOINT_VERSION:
            raise ValueError(f"{path}: not an ospace checkpoint of version {CHECKPOINT_VERSION}")
        nc = dict(s["net_config"])
        net = OSpaceNet(**{**nc, "widths": tuple(nc["widths"])})
        net.load_state_dict(s["net"])
        net.eval()
        grid = Grid(tuple(s["grid"]["extent"]), s["grid"]["cell"])
        enc = None if s["room_encoder"] is None else RoomEncoder.from_state(_to_numpy(s["room_encoder"]))
        det = cls(net=net, grid=grid, normalizer=Normalizer.from_state(s["normalizer"]), room_encoder=enc,
                  room_vectors={tuple(k): v.numpy() for k, v in s["room_vectors"]}, D=s["D"], stride=s["stride"],
                  config=s["config"], history=s["history"], max_people=s["max_people"])
        if s["decoder"] is not None:
            det.decoder = Decoder(grid=grid, **s["decoder"])
        det.decoders = {T: Decoder(grid=grid, **p) for T, p in s["decoders"].items()}
        return det
