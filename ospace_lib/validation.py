"""The one boundary check: every array a user hands the library passes through here.

A frame's positions and orientations (:func:`check_positions`), angles wrapped to
(-pi, pi] (:func:`wrap_angle`), and the room geometry's extents, point arrays, positive
numbers and image sizes. Each check returns clean float arrays or raises a
:class:`ValueError` that says what was expected and what was given.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle", "check_positions", "check_extent", "check_points", "check_positive",
           "check_image_size"]


def wrap_angle(a):
    """Wrap angles (radians) to the interval (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi  # [-pi, pi)
    return np.where(w <= -np.pi, w + 2 * np.pi, w)


def check_positions(xy, yaw) -> tuple[np.ndarray, np.ndarray]:
    """One frame's positions (P, 2) in metres and orientations (P,) in radians as float
    arrays; a ValueError if a value is not a finite number, if ``xy`` is not (P, 2) (a
    transposed (2, P) array is refused, not silently reshaped) or the lengths differ.
    An empty frame may be given as any empty arrays."""
    try:
        xy = np.asarray(xy, dtype=float)
        yaw = np.asarray(yaw, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"positions and orientations must be numbers ({e})") from None
    if xy.size == 0 and yaw.size == 0:
        return np.zeros((0, 2)), np.zeros(0)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"positions must have shape (P, 2), one (x, y) row a person; got {xy.shape}")
    if yaw.ndim != 1:
        raise ValueError(f"orientations must have shape (P,), one angle a person; got {yaw.shape}")
    if len(xy) != len(yaw):
        raise ValueError(f"{len(xy)} positions but {len(yaw)} orientations")
    if not (np.all(np.isfinite(xy)) and np.all(np.isfinite(yaw))):
        raise ValueError("positions and orientations must be finite (no NaN or inf)")
    return xy, yaw


def check_extent(extent) -> tuple:
    """``(xmin, ymin, xmax, ymax)`` as four floats, with ``xmax > xmin`` and ``ymax > ymin``."""
    try:
        e = np.asarray(extent, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be (xmin, ymin, xmax, ymax) numbers, got {extent!r}") from None
    if e.size != 4 or not np.all(np.isfinite(e)):
        raise ValueError(f"extent must be 4 finite numbers (xmin, ymin, xmax, ymax), got {extent!r}")
    if not (e[2] > e[0] and e[3] > e[1]):
        raise ValueError(f"extent must have xmax > xmin and ymax > ymin, got {tuple(e.tolist())}")
    return tuple(float(v) for v in e)


def check_points(a, name, dim=2) -> np.ndarray:
    """A finite float array ``(N, dim)`` (one point may be given flat); ``name`` goes in the message."""
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric (N, {dim}) array") from None
    if arr.ndim == 1 and arr.size == dim:
        arr = arr.reshape(1, dim)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"{name} must have shape (N, {dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        raise ValueError(f"{name} has non-finite values (NaN or inf) in row(s) {bad[:10].tolist()}")
    return arr


def check_positive(v, name) -> float:
    """A positive finite float."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return f


def check_image_size(size) -> tuple:
    """``(width, height)``: two positive whole numbers of pixels."""
    try:
        w, h = (int(s) for s in size)
        ok = all(float(s) == int(s) for s in size)
    except (TypeError, ValueError):
        raise ValueError(f"image_size must be (width, height) in pixels, got {size!r}") from None
    if not ok or w < 1 or h < 1:
        raise ValueError(f"image_size must be two positive integers (width, height), got {size!r}")
    return (w, h)
