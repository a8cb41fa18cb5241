"""Flips of the room: across the vertical axis, the horizontal axis, and both.

Flipping across the vertical axis maps ``x -> xmin + xmax - x`` and ``yaw -> pi - yaw``;
across the horizontal axis ``y -> ymin + ymax - y`` and ``yaw -> -yaw``. The room image
and the heatmap flip with the scene (columns for x, rows for y: both are stored with
row 0 at the smallest y), and group labels stay.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FLIPS", "flip_name", "flip_frame", "flip_array", "flip_extent_point"]

#: (flip x, flip y) for the identity and the three flips: 4 versions of every frame.
FLIPS = ((False, False), (True, False), (False, True), (True, True))


def flip_name(flip) -> str:
    return {(False, False): "original", (True, False): "flip-x", (False, True): "flip-y", (True, True): "flip-xy"}[tuple(flip)]


def flip_extent_point(xy, extent, flip) -> np.ndarray:
    """Flip floor points within ``extent``."""
    fx, fy = flip
    x0, y0, x1, y1 = extent
    xy = np.array(xy, dtype=float, copy=True).reshape(-1, 2)
    if fx:
        xy[:, 0] = x0 + x1 - xy[:, 0]
    if fy:
        xy[:, 1] = y0 + y1 - xy[:, 1]
    return xy


def flip_frame(frame, extent, flip):
    """The frame seen in the flipped room (same ids and groups)."""
    fx, fy = flip
    yaw = frame.yaw
    if fx:
        yaw = np.pi - yaw
    if fy:
        yaw = -yaw
    return frame.replace(xy=flip_extent_point(frame.xy, extent, flip), yaw=yaw, check_units=False)


def flip_array(a, flip):
    """Flip an image or heatmap stored with rows along y and columns along x."""
    fx, fy = flip
    a = np.asarray(a)
    if fx:
        a = a[:, ::-1]
    if fy:
        a = a[::-1]
    return np.ascontiguousarray(a)
