"""People features: the paper's 18 numbers a person, padded into a fixed number of slots.

Per person: x and y normalised with the training frames' mean and standard deviation,
and the yaw one-hot in 16 buckets of 22.5 degrees. Bucket ``b`` covers
``[b*22.5 - 11.25, b*22.5 + 11.25)`` degrees, so 0 degrees sits in the middle of bucket 0
and 359 and 1 degree share it. A scene is ``M = 25`` slots: the first P are people, the
rest zeros, and a boolean mask says which slots are real.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .validation import _which

__all__ = ["N_BUCKETS", "MAX_PEOPLE", "SlotError", "yaw_bucket", "yaw_one_hot", "Normalizer", "encode_scenes"]

N_BUCKETS = 16
MAX_PEOPLE = 25


class SlotError(ValueError):
    """A frame has more people than the scene has slots."""


def yaw_bucket(yaw, n_buckets: int = N_BUCKETS) -> np.ndarray:
    """Bucket index of each orientation (radians, any range): 0 .. n_buckets-1."""
    yaw = np.asarray(yaw, dtype=float)
    if not np.all(np.isfinite(yaw)):
        raise ValueError("yaw must be finite")
    width = 2 * np.pi / n_buckets
    return (np.floor(yaw / width + 0.5).astype(np.int64)) % n_buckets


def yaw_one_hot(yaw, n_buckets: int = N_BUCKETS) -> np.ndarray:
    """One-hot rows (P, n_buckets) of :func:`yaw_bucket`."""
    b = yaw_bucket(yaw, n_buckets)
    out = np.zeros(b.shape + (n_buckets,), dtype=np.float32)
    np.put_along_axis(out, b[..., None], 1.0, axis=-1)
    return out


@dataclass
class Normalizer:
    """x/y standardisation fitted on training positions (metres)."""

    mean: np.ndarray | None = None
    std: np.ndarray | None = None

    def fit(self, frames: Sequence) -> "Normalizer":
        xy = np.concatenate([f.xy for f in frames if f.n_people])
        self.mean = xy.mean(axis=0)
        self.std = xy.std(axis=0)
        if np.any(self.std <= 0):
            raise ValueError("training positions have zero spread on an axis")
        return self

    def transform(self, xy) -> np.ndarray:
        if self.mean is None:
            raise RuntimeError("Normalizer is not fitted")
        return (np.asarray(xy, dtype=float) - self.mean) / self.std

    def state(self) -> dict:
        return {"mean": np.asarray(self.mean).tolist(), "std": np.asarray(self.std).tolist()}

    @classmethod
    def from_state(cls, s: dict) -> "Normalizer":
        return cls(mean=np.asarray(s["mean"], float), std=np.asarray(s["std"], float))


def encode_scenes(frames: Sequence, normalizer: Normalizer, max_people: int = MAX_PEOPLE,
                  source: str = "") -> tuple[np.ndarray, np.ndarray]:
    """Encode frames as ``(N, M, 18)`` float32 features and an ``(N, M)`` boolean mask.

    Raises :class:`SlotError` naming the frame (and ``source``, e.g. the dataset) when a
    frame has more than ``max_people`` people.
    """
    n = len(frames)
    feats = np.zeros((n, max_people, 2 + N_BUCKETS), dtype=np.float32)
    mask = np.zeros((n, max_people), dtype=bool)
    for k, f in enumerate(frames):
        p = f.n_people
        if p > max_people:
            where = f"{source}: " if source else ""
            raise SlotError(where + _which(f, f"{p} people, more than the {max_people} slots of the scene; "
                                              f"train with max_people >= {p}, or run a trained model on each "
                                              "neighbourhood (ospace_lib.neighbourhoods.predict_by_neighbourhood)"))
        if p:
            feats[k, :p, :2] = normalizer.transform(f.xy)
            feats[k, :p, 2:] = yaw_one_hot(f.yaw)
            mask[k, :p] = True
    return feats, mask
