"""Overhead room maps, and the camera geometry that relates camera pixels to the floor.

The paper feeds its network an overhead image of the room ("a 2D map of important
features of the room": walls, tables...), annotated by hand through the datasets' camera
calibration: a floor point ``(x, y, 0)`` is projected into a camera frame to locate the
room items on the floor plane. This module provides both halves:

* the **map**: a :class:`Room` is an axis-aligned floor rectangle (its ``extent``) with
  :class:`RoomItem` polygons on it; :func:`render_map` rasterises it into an RGB image
  with a fixed :data:`PALETTE`. For Cocktail Party, whose camera frames are not
  available, :func:`cocktail_party_room` draws the map from the known extent (walls) and
  from where nobody stands in the *training* frames (:func:`occupancy_items`);
* the **camera**: a pinhole :class:`Camera` with OpenCV's distortion model, the floor
  homography ``H = K [r1 r2 t]``, pixel <-> floor conversions, warping a camera image to
  the overhead map and back, and checkerboard calibration from synthetic views
  (:func:`render_checkerboard_views`, :func:`calibrate_camera`).

Conventions
-----------
* Metres and radians. The world frame is the floor: ``x``, ``y`` on the floor, ``z`` up,
  floor at ``z = 0``. Cameras follow OpenCV: ``rvec``, ``tvec`` map world to camera
  coordinates (``X_cam = R X_world + t``), the camera looks along its ``+z``, image ``u``
  to the right and ``v`` down, integer pixel coordinates at pixel centres.
* Map pixels: an overhead map of ``extent = (xmin, ymin, xmax, ymax)`` at ``ppm`` pixels
  per metre has ``H = round(height * ppm)`` rows and ``W = round(width * ppm)`` columns.
  Column ``c`` covers ``x`` in ``[xmin + c/ppm, xmin + (c+1)/ppm)`` and row ``r`` covers
  ``y`` in ``[ymin + r/ppm, ymin + (r+1)/ppm)``: **row 0 is the smallest y**, so show a
  map with ``plt.imshow(img, origin="lower", extent=(xmin, xmax, ymin, ymax))``.
  A pixel belongs to a polygon when its centre does (even-odd rule).

Nothing here keeps global state; every function validates its inputs and raises a
:class:`ValueError` that says what is wrong.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import cv2
import numpy as np

__all__ = [
    "KINDS",
    "PALETTE",
    "DRAW_ORDER",
    "RoomItem",
    "Room",
    "map_shape",
    "map_pixel_to_floor",
    "polygon_mask",
    "render_map",
    "occupancy_counts",
    "occupancy_items",
    "cocktail_party_room",
    "Camera",
    "render_camera_view",
    "board_points",
    "CheckerboardViews",
    "render_checkerboard_views",
    "Calibration",
    "calibrate_camera",
]

#: Item kinds a :class:`RoomItem` may have. ``"unvisited"`` is floor where nobody stands.
KINDS = ("wall", "table", "door", "obstacle", "unvisited")

#: RGB colour (uint8) of the bare floor and of each item kind in :func:`render_map`.
PALETTE = {
    "floor": (240, 240, 240),      # near white
    "unvisited": (160, 180, 215),  # pale blue
    "obstacle": (200, 60, 60),     # red
    "table": (150, 100, 40),       # brown
    "wall": (20, 20, 20),          # near black
    "door": (60, 170, 60),         # green
}

#: Order in which kinds are painted (later kinds cover earlier ones; a door in a wall
#: shows as a door). Items of one kind are painted in the room's order.
DRAW_ORDER = ("unvisited", "obstacle", "table", "wall", "door")

# pixel centres this close (metres) to a polygon edge count as on it
_EDGE_EPS = 1e-9

# undistortPoints runs a fixed 5 iterations by default; iterate to convergence instead.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)


# --------------------------------------------------------------------------------------
# validation helpers


def _check_extent(extent) -> tuple:
    try:
        e = np.asarray(extent, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be (xmin, ymin, xmax, ymax) numbers, got {extent!r}") from None
    if e.size != 4 or not np.all(np.isfinite(e)):
        raise ValueError(f"extent must be 4 finite numbers (xmin, ymin, xmax, ymax), got {extent!r}")
    if not (e[2] > e[0] and e[3] > e[1]):
        raise ValueError(f"extent must have xmax > xmin and ymax > ymin, got {tuple(e.tolist())}")
    return tuple(float(v) for v in e)


def _check_points(a, name, dim=2) -> np.ndarray:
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


def _check_positive(v, name) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return f


def _check_image_size(size) -> tuple:
    try:
        w, h = (int(s) for s in size)
        ok = all(float(s) == int(s) for s in size)
    except (TypeError, ValueError):
        raise ValueError(f"image_size must be (width, height) in pixels, got {size!r}") from None
    if not ok or w < 1 or h < 1:
        raise ValueError(f"image_size must be two positive integers (width, height), got {size!r}")
    return (w, h)


# --------------------------------------------------------------------------------------
# room layout


@dataclass(frozen=True, eq=False)
class RoomItem:
    """One item on the floor: a kind and a polygon.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    polygon : array_like, shape (K, 2)
        Vertices in metres, in order (either orientation), K >= 3, non-zero area. The
        polygon is closed implicitly. Stored as a read-only float array.
    """

    kind: str
    polygon: np.ndarray

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown item kind {self.kind!r}; expected one of {KINDS}")
        p = _check_points(self.polygon, "polygon").copy()
        if len(p) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(p)}")
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        if not area > 0:
            raise ValueError(f"{self.kind} polygon has zero area: {p.tolist()}")
        p.setflags(write=False)
        object.__setattr__(self, "polygon", p)

    @classmethod
    def rectangle(cls, kind: str, x0: float, y0: float, x1: float, y1: float) -> "RoomItem":
        """An axis-aligned rectangle ``[x0, x1] x [y0, y1]`` (metres)."""
        vals = [float(v) for v in (x0, y0, x1, y1)]
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"rectangle corners must be finite, got {vals}")
        x0, y0, x1, y1 = vals
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"rectangle needs x1 > x0 and y1 > y0, got ({x0}, {y0}, {x1}, {y1})")
        return cls(kind, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])

    def flipped(self, extent, horizontal: bool = False, vertical: bool = False) -> "RoomItem":
        """The item mirrored inside ``extent``: x -> xmin+xmax-x and/or y -> ymin+ymax-y."""
        xmin, ymin, xmax, ymax = _check_extent(extent)
        p = np.array(self.polygon)
        if horizontal:
            p[:, 0] = xmin + xmax - p[:, 0]
        if vertical:
            p[:, 1] = ymin + ymax - p[:, 1]
        return RoomItem(self.kind, p)

    def __repr__(self):
        lo, hi = self.polygon.min(axis=0), self.polygon.max(axis=0)
        return (f"RoomItem({self.kind!r}, {len(self.polygon)} vertices, "
                f"x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f})")


@dataclass(frozen=True, eq=False)
class Room:
    """An axis-aligned floor rectangle with items on it.

    Parameters
    ----------
    extent : (xmin, ymin, xmax, ymax)
        The floor rectangle in metres.
    items : sequence of RoomItem
        Stored as a tuple. Items may extend past the extent (they are clipped when drawn).
    """

    extent: tuple
    items: tuple = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "extent", _check_extent(self.extent))
        items = tuple(self.items)
        for k, it in enumerate(items):
            if not isinstance(it, RoomItem):
                raise ValueError(f"items[{k}] is a {type(it).__name__}, expected RoomItem")
        object.__setattr__(self, "items", items)

    @property
    def width(self) -> float:
        """Extent along x, metres."""
        return self.extent[2] - self.extent[0]

    @property
    def height(self) -> float:
        """Extent along y, metres."""
        return self.extent[3] - self.extent[1]

    @classmethod
    def empty(cls, extent) -> "Room":
        """A room with no items."""
        return cls(extent, ())

    @classmethod
    def walled(cls, extent, thickness: float = 0.1) -> "Room":
        """A room whose border is four wall items of ``thickness`` metres, inside the extent.

        The bottom (y = ymin) and top walls run the full width; the left and right walls
        run the full height (the corners overlap, which draws the same).
        """
        xmin, ymin, xmax, ymax = _check_extent(extent)
        t = _check_positive(thickness, "thickness")
        if 2 * t >= min(xmax - xmin, ymax - ymin):
            raise ValueError(f"wall thickness {t} m leaves no floor in a {xmax - xmin} x {ymax - ymin} m room")
        rect = RoomItem.rectangle
        walls = (
            rect("wall", xmin, ymin, xmax, ymin + t),
            rect("wall", xmin, ymax - t, xmax, ymax),
            rect("wall", xmin, ymin, xmin + t, ymax),
            rect("wall", xmax - t, ymin, xmax, ymax),
        )
        return cls((xmin, ymin, xmax, ymax), walls)

    def with_items(self, *items: RoomItem) -> "Room":
        """A copy with ``items`` appended."""
        return Room(self.extent, self.items + tuple(items))

    def items_of(self, kind: str) -> list:
        """The items of one kind, in order."""
        if kind not in KINDS:
            raise ValueError(f"unknown item kind {kind!r}; expected one of {KINDS}")
        return [it for it in self.items if it.kind == kind]

    def flipped(self, horizontal: bool = False, vertical: bool = False) -> "Room":
        """The room mirrored: x -> xmin+xmax-x (``horizontal``) and/or y -> ymin+ymax-y.

        Matches the paper's augmentation; ``render_map(room.flipped(True, False))`` equals
        ``render_map(room)[:, ::-1]`` and ``flipped(False, True)`` equals ``[::-1]`` for
        items whose edges lie on the pixel grid.
        """
        return Room(self.extent, tuple(it.flipped(self.extent, horizontal, vertical) for it in self.items))

    def __repr__(self):
        counts = {}
        for it in self.items:
            counts[it.kind] = counts.get(it.kind, 0) + 1
        return f"Room(extent={self.extent}, items={counts})"


# --------------------------------------------------------------------------------------
# rasterising


def map_shape(extent, px_per_m: float = 32) -> tuple:
    """``(H, W)`` of the overhead map: ``(round(height * ppm), round(width * ppm))``."""
    xmin, ymin, xmax, ymax = _check_extent(extent)
    ppm = _check_positive(px_per_m, "px_per_m")
    h, w = int(round((ymax - ymin) * ppm)), int(round((xmax - xmin) * ppm))
    if h < 1 or w < 1:
        raise ValueError(f"a {xmax - xmin} x {ymax - ymin} m extent at {ppm} px/m gives an empty map ({h} x {w})")
    return h, w


def map_pixel_to_floor(extent, px_per_m: float = 32) -> np.ndarray:
    """The 3x3 matrix taking map pixel ``(c, r, 1)`` to floor ``(x, y, 1)`` (pixel centres).

    ``x = xmin + (c + 0.5) / ppm`` and ``y = ymin + (r + 0.5) / ppm``.
    """
    xmin, ymin, _, _ = _check_extent(extent)
    ppm = _check_positive(px_per_m, "px_per_m")
    return np.array([[1 / ppm, 0, xmin + 0.5 / ppm], [0, 1 / ppm, ymin + 0.5 / ppm], [0, 0, 1.0]])


def polygon_mask(polygon, extent, px_per_m: float = 32) -> np.ndarray:
    """Boolean ``(H, W)`` mask of the map pixels whose centres lie inside ``polygon``.

    Even-odd rule on pixel centres ``(xmin + (c+0.5)/ppm, ymin + (r+0.5)/ppm)``; a centre
    on an edge (within 1e-9 m) counts as inside, so the mask of a mirrored polygon is the
    mirrored mask. A rectangle whose edges lie on the pixel grid covers exactly the
    pixels inside it.
    """
    p = _check_points(polygon, "polygon")
    if len(p) < 3:
        raise ValueError(f"a polygon needs at least 3 vertices, got {len(p)}")
    xmin, ymin, _, _ = _check_extent(extent)
    h, w = map_shape(extent, px_per_m)
    ppm = float(px_per_m)
    xc = xmin + (np.arange(w) + 0.5) / ppm
    yc = ymin + (np.arange(h) + 0.5) / ppm
    mask = np.zeros((h, w), dtype=bool)
    c0, c1 = np.searchsorted(xc, p[:, 0].min(), "left"), np.searchsorted(xc, p[:, 0].max(), "right")
    r0, r1 = np.searchsorted(yc, p[:, 1].min(), "left"), np.searchsorted(yc, p[:, 1].max(), "right")
    if c0 >= c1 or r0 >= r1:
        return mask
    xs, ys = xc[c0:c1], yc[r0:r1]
    inside = np.zeros((len(ys), len(xs)), dtype=bool)
    on_edge = np.zeros_like(inside)
    eps = _EDGE_EPS
    for (x1, y1), (x2, y2) in zip(p, np.roll(p, -1, axis=0)):
        if y1 == y2:  # never crosses a horizontal ray; only centres lying on it matter
            rows = np.abs(ys - y1) <= eps
            if rows.any():
                on_edge[rows] |= (xs >= min(x1, x2) - eps) & (xs <= max(x1, x2) + eps)
            continue
        crosses = (y1 > ys) != (y2 > ys)
        if crosses.any():
            xint = x1 + (ys[crosses] - y1) * (x2 - x1) / (y2 - y1)
            inside[crosses] ^= xs[None, :] < xint[:, None]
        span = (ys >= min(y1, y2) - eps) & (ys <= max(y1, y2) + eps)
        if span.any():
            xint = x1 + (ys[span] - y1) * (x2 - x1) / (y2 - y1)
            on_edge[span] |= np.abs(xs[None, :] - xint[:, None]) <= eps
    inside |= on_edge
    mask[r0:r1, c0:c1] = inside
    return mask


def render_map(room: Room, px_per_m: float = 32) -> np.ndarray:
    """Rasterise ``room`` into an RGB overhead map.

    Parameters
    ----------
    room : Room
    px_per_m : float
        Pixels per metre.

    Returns
    -------
    ndarray of uint8, shape (H, W, 3)
        ``H = round(height * ppm)``, ``W = round(width * ppm)``; row 0 is the smallest y
        (display with ``origin="lower"``). Floor is ``PALETTE["floor"]``; items are painted
        kind by kind in :data:`DRAW_ORDER`, each in ``PALETTE[kind]``, a pixel taking an
        item's colour when its centre lies inside the item's polygon.
    """
    if not isinstance(room, Room):
        raise ValueError(f"room must be a Room, got {type(room).__name__}")
    h, w = map_shape(room.extent, px_per_m)
    img = np.empty((h, w, 3), dtype=np.uint8)
    img[:] = PALETTE["floor"]
    for kind in DRAW_ORDER:
        for it in room.items:
            if it.kind == kind:
                img[polygon_mask(it.polygon, room.extent, px_per_m)] = PALETTE[kind]
    return img


# --------------------------------------------------------------------------------------
# where people stand


def _grid(extent, cell):
    xmin, ymin, xmax, ymax = _check_extent(extent)
    cell = _check_positive(cell, "cell")

    def count(length):
        n = length / cell
        return max(1, int(round(n)) if abs(n - round(n)) < 1e-9 else int(math.ceil(n)))

    return (xmin, ymin, xmax, ymax), cell, count(ymax - ymin), count(xmax - xmin)


def occupancy_counts(positions, extent, cell: float = 0.5) -> np.ndarray:
    """How many floor positions fall in each ``cell`` x ``cell`` square of the extent.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Floor positions in metres (for example every person of every training frame).
    extent : (xmin, ymin, xmax, ymax)
    cell : float
        Cell side in metres. The grid starts at ``(xmin, ymin)``; when the extent is not
        a whole number of cells the last row/column is cut at the extent.

    Returns
    -------
    ndarray of int, shape (ny, nx)
        ``counts[j, i]`` counts positions with ``xmin + i*cell <= x < xmin + (i+1)*cell``
        and likewise for y (cells are half-open; a position exactly on ``xmax`` or
        ``ymax`` counts in the last cell). Positions outside the extent fall in no cell.
    """
    pos = _check_points(positions, "positions")
    (xmin, ymin, xmax, ymax), cell, ny, nx = _grid(extent, cell)
    counts = np.zeros((ny, nx), dtype=np.int64)
    inside = (pos[:, 0] >= xmin) & (pos[:, 0] <= xmax) & (pos[:, 1] >= ymin) & (pos[:, 1] <= ymax)
    p = pos[inside]
    ix = np.minimum(np.floor((p[:, 0] - xmin) / cell).astype(np.int64), nx - 1)
    iy = np.minimum(np.floor((p[:, 1] - ymin) / cell).astype(np.int64), ny - 1)
    np.add.at(counts, (iy, ix), 1)
    return counts


def occupancy_items(positions, extent, cell: float = 0.5, min_count: int = 1) -> list:
    """One ``"unvisited"`` square for every grid cell with fewer than ``min_count`` positions.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Floor positions in metres (all people of all training frames).
    extent : (xmin, ymin, xmax, ymax)
    cell : float
        Cell side in metres (see :func:`occupancy_counts` for the grid).
    min_count : int
        A cell is unvisited when fewer than this many positions fall in it (>= 1).

    Returns
    -------
    list of RoomItem
        Squares (cut at the extent), in row-major order: increasing y, then x.
    """
    if isinstance(min_count, bool) or not isinstance(min_count, (int, np.integer)) or min_count < 1:
        raise ValueError(f"min_count must be an integer >= 1, got {min_count!r}")
    counts = occupancy_counts(positions, extent, cell)
    (xmin, ymin, xmax, ymax), cell, _, _ = _grid(extent, cell)
    items = []
    for j, i in zip(*np.nonzero(counts < min_count)):
        x0, y0 = xmin + i * cell, ymin + j * cell
        items.append(RoomItem.rectangle("unvisited", x0, y0, min(x0 + cell, xmax), min(y0 + cell, ymax)))
    return items


def cocktail_party_room(train_frames, extent, cell: float = 0.5, min_count: int = 1,
                        wall_thickness: float = 0.1) -> Room:
    """Cocktail Party's overhead map: walls along the extent plus the never-visited floor.

    Camera frames of Cocktail Party are not available, so instead of annotating items by
    hand (as the paper did) the map is drawn from what the data says: the room's known
    extent (four walls, :meth:`Room.walled`) and the cells where nobody stands in the
    training frames (:func:`occupancy_items`). Only the frames given are looked at: pass
    the training part of the split (``dataset.frames[seq_split(len(dataset))["train"]]``)
    so that the map carries nothing from validation or test frames.

    Parameters
    ----------
    train_frames : sequence of Frame
        Objects with an ``.xy`` (P, 2) attribute in metres. Not a whole Dataset.
    extent : (xmin, ymin, xmax, ymax)
    cell, min_count : see :func:`occupancy_items`
    wall_thickness : float
        Metres.

    Returns
    -------
    Room
    """
    if hasattr(train_frames, "frames"):
        raise ValueError("pass the training frames (dataset.frames[seq_split(n)['train']]), not a whole Dataset")
    frames = list(train_frames)
    if not frames:
        raise ValueError("no training frames given")
    xys = []
    for k, f in enumerate(frames):
        if not hasattr(f, "xy"):
            raise ValueError(f"train_frames[{k}] is a {type(f).__name__} without .xy positions")
        try:
            xys.append(_check_points(f.xy, f"train_frames[{k}].xy"))
        except ValueError as e:
            raise ValueError(str(e)) from None
    positions = np.concatenate(xys)
    room = Room.walled(extent, wall_thickness)
    return room.with_items(*occupancy_items(positions, room.extent, cell, min_count))


# --------------------------------------------------------------------------------------
# cameras


def _as_vec3(v, name):
    try:
        a = np.asarray(v, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers, got {v!r}") from None
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a


def _check_K(K):
    try:
        k = np.asarray(K, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("K must be a 3x3 numeric matrix") from None
    if k.shape != (3, 3) or not np.all(np.isfinite(k)):
        raise ValueError(f"K must be a finite 3x3 matrix, got shape {k.shape}")
    if not (k[0, 0] > 0 and k[1, 1] > 0) or k[1, 0] != 0 or not np.allclose(k[2], [0, 0, 1]):
        raise ValueError(f"K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0, got {k.tolist()}")
    return k


def _check_dist(d):
    if d is None:
        return np.zeros(5)
    try:
        a = np.asarray(d, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError("dist must be an OpenCV distortion vector") from None
    if a.size not in (4, 5, 8, 12, 14) or not np.all(np.isfinite(a)):
        raise ValueError(f"dist must be 4, 5, 8, 12 or 14 finite numbers (k1 k2 p1 p2 [k3 ...]), got {a.size}")
    return a


def _grey_or_colour(image, name):
    a = np.asarray(image)
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in (1, 3, 4)) or a.size == 0:
        raise ValueError(f"{name} must be an (H, W) or (H, W, C) image, got shape {a.shape}")
    if a.dtype == bool or a.dtype.kind not in "uif":
        raise ValueError(f"{name} must be a numeric image, got dtype {a.dtype}")
    return a


@dataclass(frozen=True, eq=False, kw_only=True)
class Camera:
    """A calibrated pinhole camera in OpenCV's model, looking at the floor.

    Parameters
    ----------
    K : array_like, shape (3, 3)
        Intrinsics ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` in pixels.
    dist : array_like, optional
        OpenCV distortion coefficients ``(k1, k2, p1, p2[, k3, ...])``; zeros by default.
    rvec, tvec : array_like, shape (3,)
        World -> camera: ``X_cam = R(rvec) X_world + tvec``, world = floor coordinates in
        metres with z up and the floor at z = 0.
    image_size : (width, height)
        Pixels.

    All fields are keyword-only.
    """

    K: np.ndarray
    rvec: np.ndarray
    tvec: np.ndarray
    image_size: tuple
    dist: np.ndarray = None

    def __post_init__(self):
        object.__setattr__(self, "K", _check_K(self.K))
        object.__setattr__(self, "dist", _check_dist(self.dist))
        object.__setattr__(self, "rvec", _as_vec3(self.rvec, "rvec"))
        object.__setattr__(self, "tvec", _as_vec3(self.tvec, "tvec"))
        object.__setattr__(self, "image_size", _check_image_size(self.image_size))
        for a in (self.K, self.dist, self.rvec, self.tvec):
            a.setflags(write=False)

    # --- construction ---------------------------------------------------------------

    @classmethod
    def look_at(cls, eye_xyz, target_xyz, K, image_size, dist=None, up=(0.0, 0.0, 1.0)) -> "Camera":
        """A camera at ``eye_xyz`` looking at ``target_xyz`` (metres, world frame).

        The image's ``v`` axis points as far "down" (against ``up``) as it can; ``u`` is
        ``forward x up``. Raises ValueError when the viewing direction is parallel to
        ``up`` (a camera looking straight down needs another ``up``, e.g. ``(0, 1, 0)``).
        """
        eye, target, upv = _as_vec3(eye_xyz, "eye_xyz"), _as_vec3(target_xyz, "target_xyz"), _as_vec3(up, "up")
        fwd = target - eye
        n = np.linalg.norm(fwd)
        if n == 0:
            raise ValueError("eye_xyz and target_xyz coincide")
        fwd = fwd / n
        right = np.cross(fwd, upv)
        nr = np.linalg.norm(right)
        if nr < 1e-9 * max(1.0, np.linalg.norm(upv)):
            raise ValueError("viewing direction is parallel to `up`; pass another up vector")
        right = right / nr
        down = np.cross(fwd, right)
        R = np.stack([right, down, fwd])  # rows: camera axes in world coordinates
        rvec, _ = cv2.Rodrigues(R)
        return cls(K=K, dist=dist, rvec=rvec.reshape(3), tvec=-R @ eye, image_size=image_size)

    def replace(self, **changes) -> "Camera":
        """A copy with some fields changed."""
        kw = dict(K=self.K, dist=self.dist, rvec=self.rvec, tvec=self.tvec, image_size=self.image_size)
        kw.update(changes)
        return Camera(**kw)

    # --- geometry -------------------------------------------------------------------

    @property
    def R(self) -> np.ndarray:
        """World -> camera rotation matrix."""
        return cv2.Rodrigues(np.asarray(self.rvec, dtype=float).reshape(3, 1))[0]

    @property
    def center(self) -> np.ndarray:
        """The camera centre in world coordinates (metres)."""
        return -self.R.T @ self.tvec

    @property
    def has_distortion(self) -> bool:
        return bool(np.any(self.dist != 0))

    def depth(self, points3d) -> np.ndarray:
        """Camera-frame z (metres in front of the camera) of world points, shape (N,)."""
        p = _check_points(points3d, "points3d", 3)
        return p @ self.R[2] + self.tvec[2]

    def project(self, points3d) -> np.ndarray:
        """Pixels ``(N, 2)`` of world points ``(N, 3)`` (``cv2.projectPoints``, distortion included).

        Points at or behind the camera plane have no image and come back as NaN.
        """
        p = _check_points(points3d, "points3d", 3)
        if len(p) == 0:
            return np.zeros((0, 2))
        uv, _ = cv2.projectPoints(p.reshape(-1, 1, 3), self.rvec.reshape(3, 1), self.tvec.reshape(3, 1),
                                  self.K, self.dist)
        uv = uv.reshape(-1, 2).astype(float)
        uv[self.depth(p) <= 0] = np.nan
        return uv

    def project_floor(self, xy) -> np.ndarray:
        """Pixels ``(N, 2)`` of floor points ``(N, 2)`` metres, i.e. of ``(x, y, 0)``."""
        p = _check_points(xy, "xy")
        return self.project(np.column_stack([p, np.zeros(len(p))]))

    def floor_homography(self) -> np.ndarray:
        """``H = K [r1 r2 t]``: floor ``(x, y, 1)`` -> undistorted pixel (homogeneous).

        With ``X_cam = R (x, y, 0) + t = [r1 r2 t] (x, y, 1)``, a floor point's pinhole
        image is ``K X_cam`` up to scale; the scale (third component) is the point's
        depth in front of the camera.
        """
        R = self.R
        return self.K @ np.column_stack([R[:, 0], R[:, 1], self.tvec])

    def undistort_pixels(self, uv) -> np.ndarray:
        """Distorted pixels -> the pixels an ideal pinhole camera with the same K would see."""
        p = _check_points(uv, "uv")
        if not self.has_distortion or len(p) == 0:
            return p.copy()
        und = cv2.undistortPoints(p.reshape(-1, 1, 2), self.K, self.dist, P=self.K, criteria=_UNDISTORT_CRITERIA)
        return und.reshape(-1, 2).astype(float)

    def pixels_to_floor(self, uv) -> np.ndarray:
        """Floor points ``(N, 2)`` metres seen at pixels ``uv`` ``(N, 2)``.

        Undistorts (``cv2.undistortPoints(..., P=K)``, iterated to convergence), then
        applies the inverse floor homography. Pixels whose ray does not reach the floor
        in front of the camera (at or above the horizon) come back as NaN.
        """
        und = self.undistort_pixels(uv)
        if len(und) == 0:
            return np.zeros((0, 2))
        q = np.linalg.solve(self.floor_homography(), np.column_stack([und, np.ones(len(und))]).T).T
        out = q[:, :2] / q[:, 2:3]
        out[q[:, 2] <= 0] = np.nan
        return out

    def warp_to_map(self, image, extent, px_per_m: float = 32, border_value=0,
                    interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        """The camera image resampled onto the overhead map of ``extent``.

        Same pixel convention as :func:`render_map` (row 0 = smallest y). The image is
        undistorted first (``cv2.undistort``) when the camera has distortion, then
        ``cv2.warpPerspective`` maps it with ``H · A`` (``A`` =
        :func:`map_pixel_to_floor`). Map pixels outside the camera's view, or behind
        the camera, get ``border_value``.

        Parameters
        ----------
        image : ndarray, shape (h, w) or (h, w, C)
            A frame of this camera (``(w, h) == image_size``).
        extent : (xmin, ymin, xmax, ymax)
        px_per_m : float
        border_value : number or tuple
        interpolation : int
            OpenCV interpolation flag.
        """
        img = _grey_or_colour(image, "image")
        w, h = self.image_size
        if img.shape[:2] != (h, w):
            raise ValueError(f"image is {img.shape[1]}x{img.shape[0]} but the camera's image_size is {w}x{h}")
        mh, mw = map_shape(extent, px_per_m)
        M = self.floor_homography() @ map_pixel_to_floor(extent, px_per_m)  # map pixel -> camera pixel
        if self.has_distortion:
            img = cv2.undistort(img, self.K, self.dist)
        bv = _border(border_value, img)
        out = cv2.warpPerspective(img, M, (mw, mh), flags=interpolation | cv2.WARP_INVERSE_MAP,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=bv)
        cc, rr = np.meshgrid(np.arange(mw), np.arange(mh))
        behind = (M[2, 0] * cc + M[2, 1] * rr + M[2, 2]) <= 0
        out[behind] = bv[:out.shape[2]] if out.ndim == 3 else bv[0]
        return out


def _border(border_value, img):
    v = np.asarray(border_value, dtype=float).reshape(-1)
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise ValueError(f"border_value must be a finite number or tuple, got {border_value!r}")
    ch = img.shape[2] if img.ndim == 3 else 1
    if v.size == 1:
        v = np.repeat(v, max(ch, 1))
    if v.size < ch:
        raise ValueError(f"border_value has {v.size} values for a {ch}-channel image")
    return tuple(float(x) for x in v[:4]) + (0.0,) * (4 - min(4, v.size))


def render_camera_view(camera: Camera, overhead_map, extent, px_per_m: float = 32, border_value=0,
                       interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
    """The synthetic frame ``camera`` would see of a floor painted with ``overhead_map``.

    For every camera pixel: undistort it, follow its ray to the floor through the inverse
    homography ``(H · A)^-1`` and sample the map there (``cv2.remap``). For a camera
    without distortion this is ``cv2.warpPerspective(overhead_map, H · A, image_size)``;
    doing the inverse mapping explicitly also handles lens distortion and the horizon
    (pixels whose ray never meets the floor get ``border_value``).

    Parameters
    ----------
    camera : Camera
    overhead_map : ndarray, shape (H, W) or (H, W, C)
        A map in :func:`render_map`'s convention for ``extent`` and ``px_per_m``.
    extent : (xmin, ymin, xmax, ymax)
    px_per_m : float

    Returns
    -------
    ndarray, shape (h, w[, C]), same dtype as the map.
    """
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be a Camera, got {type(camera).__name__}")
    m = _grey_or_colour(overhead_map, "overhead_map")
    mh, mw = map_shape(extent, px_per_m)
    if m.shape[:2] != (mh, mw):
        raise ValueError(f"overhead_map is {m.shape[1]}x{m.shape[0]} but extent {extent} at {px_per_m} px/m "
                         f"needs {mw}x{mh}")
    w, h = camera.image_size
    uu, vv = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    und = camera.undistort_pixels(np.column_stack([uu.ravel(), vv.ravel()]))
    M = camera.floor_homography() @ map_pixel_to_floor(extent, px_per_m)
    q = np.linalg.solve(M, np.column_stack([und, np.ones(len(und))]).T)
    ok = q[2] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        mx = np.where(ok, q[0] / q[2], -1e6).reshape(h, w).astype(np.float32)
        my = np.where(ok, q[1] / q[2], -1e6).reshape(h, w).astype(np.float32)
    mx = np.clip(mx, -1e6, 1e6)
    my = np.clip(my, -1e6, 1e6)
    return cv2.remap(m, mx, my, interpolation, borderMode=cv2.BORDER_CONSTANT,
                     borderValue=_border(border_value, m))


# --------------------------------------------------------------------------------------
# calibration


def _check_pattern(pattern_size, square):
    try:
        cols, rows = (int(v) for v in pattern_size)
        ok = all(float(v) == int(v) for v in pattern_size)
    except (TypeError, ValueError):
        raise ValueError(f"pattern_size must be (columns, rows) of inner corners, got {pattern_size!r}") from None
    if not ok or cols < 3 or rows < 3:
        raise ValueError(f"pattern_size must be two integers >= 3 (inner corners), got {pattern_size!r}")
    return (cols, rows), _check_positive(square, "square")


def board_points(pattern_size=(9, 6), square: float = 0.05) -> np.ndarray:
    """The board's inner corners ``(cols*rows, 3)`` in board coordinates (metres, z = 0).

    Row by row, x fastest: corner ``k`` is at ``((k % cols) * square, (k // cols) * square, 0)``
    (OpenCV's order for ``findChessboardCorners``).
    """
    (cols, rows), square = _check_pattern(pattern_size, square)
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    return np.column_stack([g, np.zeros(len(g))]).astype(np.float32)


class CheckerboardViews(NamedTuple):
    """Synthetic calibration images and the board poses that made them."""

    images: list          #: uint8 grey images (h, w)
    rvecs: list           #: true board -> camera rotations (3,)
    tvecs: list           #: true board -> camera translations (3,) metres
    object_points: np.ndarray  #: :func:`board_points`


def render_checkerboard_views(camera: Camera, pattern_size=(9, 6), square: float = 0.05, n_views: int = 12,
                              seed: int = 0, texels_per_square: int = 16) -> CheckerboardViews:
    """Grey images of a planar checkerboard seen by ``camera`` from ``n_views`` random poses.

    Only the camera's intrinsics matter (K, dist, image_size); the board moves in front
    of it: about 0.45-0.7 of the image wide, tilted up to about 35 degrees, always fully
    in view. The board has ``(cols+1) x (rows+1)`` squares with a one-square white margin
    on a dark background.

    Rendering goes through the distortion model, so calibration has a real distortion
    to recover: every pixel is undistorted once (``cv2.undistortPoints``, shared by all
    views), its ray is intersected with the board plane (inverse of ``K [r1 r2 t]``), and
    a board texture of ``texels_per_square`` texels a square is sampled there
    (``cv2.remap``, bilinear: edges come out anti-aliased over about a texel).

    Parameters
    ----------
    camera : Camera
    pattern_size : (cols, rows)
        Inner corners.
    square : float
        Square side in metres.
    n_views : int
    seed : int
        Seeds the poses; the same arguments give the same images.
    texels_per_square : int
        Texture resolution (4..128).

    Returns
    -------
    CheckerboardViews
        ``images`` (uint8 grey), true ``rvecs``/``tvecs`` (board -> camera), ``object_points``.
    """
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be a Camera, got {type(camera).__name__}")
    (cols, rows), square = _check_pattern(pattern_size, square)
    for name, v, lo_, hi_ in (("n_views", n_views, 1, 10_000), ("texels_per_square", texels_per_square, 4, 128)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo_ <= v <= hi_:
            raise ValueError(f"{name} must be an integer in {lo_}..{hi_}, got {v!r}")
    rng = np.random.default_rng(seed)
    K, dist = camera.K, camera.dist
    w, h = camera.image_size
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    bw = (cols + 1) * square
    centre = np.array([(cols - 1) / 2 * square, (rows - 1) / 2 * square, 0.0])
    lo, hi = -2 * square, np.array([cols + 1, rows + 1]) * square  # paper incl. margin
    outline = np.array([[lo, lo, 0], [hi[0], lo, 0], [hi[0], hi[1], 0], [lo, hi[1], 0],
                        [centre[0], lo, 0], [centre[0], hi[1], 0], [lo, centre[1], 0], [hi[0], centre[1], 0]])

    # the texture: texel (i, j) covers board a in [lo + i/tpm, lo + (i+1)/tpm), b likewise
    tps = int(texels_per_square)
    sq = np.indices((rows + 3, cols + 3)).sum(axis=0) % 2  # squares -2..cols, -2..rows
    tex = np.where(sq == 0, 15, 245).astype(np.uint8)
    tex[0, :] = tex[-1, :] = tex[:, 0] = tex[:, -1] = 245  # the white margin
    tex = np.kron(tex, np.ones((tps, tps), dtype=np.uint8))
    tpm = tps / square

    # one ray per pixel, shared by all views (the lens does not move)
    uu, vv = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    pix = np.column_stack([uu.ravel(), vv.ravel()])
    if np.any(dist != 0):
        rays = cv2.undistortPoints(pix.reshape(-1, 1, 2), K, dist, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
    else:
        rays = np.linalg.solve(K, np.column_stack([pix, np.ones(len(pix))]).T).T[:, :2]
    xn, yn = rays[:, 0].copy(), rays[:, 1].copy()

    images, rvecs, tvecs = [], [], []
    for _ in range(n_views):
        for _attempt in range(200):
            frac = rng.uniform(0.45, 0.7)
            Z = fx * bw / (frac * w)
            rv = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.35, 0.35)])
            R = cv2.Rodrigues(rv.reshape(3, 1))[0]
            u0, v0 = cx + rng.uniform(-0.15, 0.15) * w, cy + rng.uniform(-0.15, 0.15) * h
            t = Z * np.array([(u0 - cx) / fx, (v0 - cy) / fy, 1.0]) - R @ centre
            if np.any((outline @ R.T + t)[:, 2] <= 0.05):
                continue
            uv, _ = cv2.projectPoints(outline.reshape(-1, 1, 3), rv.reshape(3, 1), t.reshape(3, 1), K, dist)
            uv = uv.reshape(-1, 2)
            if uv[:, 0].min() > 4 and uv[:, 1].min() > 4 and uv[:, 0].max() < w - 5 and uv[:, 1].max() < h - 5:
                break
        else:
            raise ValueError("could not place the board inside the image; is the image tiny or K odd?")
        G = np.linalg.inv(np.column_stack([R[:, 0], R[:, 1], t]))  # camera ray -> board (a, b, 1)
        d = G[2, 0] * xn + G[2, 1] * yn + G[2, 2]
        front = d > 0
        d = np.where(front, d, 1.0)
        mx = np.where(front, ((G[0, 0] * xn + G[0, 1] * yn + G[0, 2]) / d - lo) * tpm - 0.5, -1e6)
        my = np.where(front, ((G[1, 0] * xn + G[1, 1] * yn + G[1, 2]) / d - lo) * tpm - 0.5, -1e6)
        mx = np.clip(mx, -1e6, 1e6).astype(np.float32).reshape(h, w)
        my = np.clip(my, -1e6, 1e6).astype(np.float32).reshape(h, w)
        img = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=70)
        images.append(img)
        rvecs.append(rv)
        tvecs.append(t)
    return CheckerboardViews(images, rvecs, tvecs, board_points((cols, rows), square))


class Calibration(NamedTuple):
    """What :func:`calibrate_camera` recovers."""

    K: np.ndarray          #: 3x3 intrinsics
    dist: np.ndarray       #: distortion (k1, k2, p1, p2, k3)
    rms: float             #: RMS reprojection error over all corners, pixels
    rvecs: list            #: per view, board -> camera
    tvecs: list            #: per view, board -> camera (metres)
    image_size: tuple      #: (width, height)
    image_points: list     #: per view, detected corners (N, 2) pixels
    per_view_rms: np.ndarray  #: per view RMS reprojection error, pixels

    def camera(self, rvec=(0.0, 0.0, 0.0), tvec=(0.0, 0.0, 0.0)) -> Camera:
        """A :class:`Camera` with these intrinsics and the given world -> camera pose."""
        return Camera(K=self.K, dist=self.dist, rvec=rvec, tvec=tvec, image_size=self.image_size)


def calibrate_camera(images: Sequence, pattern_size=(9, 6), square: float = 0.05) -> Calibration:
    """Calibrate intrinsics from checkerboard images (OpenCV's Zhang method).

    Each view: ``cv2.findChessboardCorners`` (adaptive threshold, normalised image), then
    ``cv2.cornerSubPix`` with a window scaled to the squares' size; then
    ``cv2.calibrateCamera`` on all views (model k1, k2, p1, p2, k3).

    Parameters
    ----------
    images : sequence of ndarray
        At least 3 grey or colour images of one size.
    pattern_size : (cols, rows)
        Inner corners of the board.
    square : float
        Side of a square in metres (sets the scale of ``tvecs``).

    Raises
    ------
    ValueError
        On malformed images, and naming the view index when a view's corners are not found.
    """
    (cols, rows), square = _check_pattern(pattern_size, square)
    if isinstance(images, np.ndarray) and images.ndim == 2:
        raise ValueError("images must be a sequence of views, got a single 2-D image")
    try:
        imgs = list(images)
    except TypeError:
        raise ValueError(f"images must be a sequence of views, got {type(images).__name__}") from None
    if len(imgs) < 3:
        raise ValueError(f"need at least 3 calibration views, got {len(imgs)}")
    size = None
    greys = []
    for k, im in enumerate(imgs):
        a = _grey_or_colour(im, f"images[{k}]")
        if a.dtype != np.uint8:
            raise ValueError(f"images[{k}] must be uint8, got {a.dtype}")
        if a.ndim == 3:
            a = cv2.cvtColor(a, cv2.COLOR_RGB2GRAY) if a.shape[2] == 3 else (
                cv2.cvtColor(a, cv2.COLOR_RGBA2GRAY) if a.shape[2] == 4 else a[:, :, 0])
        if size is None:
            size = (a.shape[1], a.shape[0])
        elif (a.shape[1], a.shape[0]) != size:
            raise ValueError(f"images[{k}] is {a.shape[1]}x{a.shape[0]}, images[0] is {size[0]}x{size[1]}")
        greys.append(np.ascontiguousarray(a))

    obj = board_points((cols, rows), square)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE
    sub_criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    image_points = []
    for k, g in enumerate(greys):
        found, corners = cv2.findChessboardCorners(g, (cols, rows), flags=flags)
        if not found or corners is None or len(corners) != cols * rows:
            raise ValueError(f"view {k}: no {cols}x{rows} chessboard corners found")
        c = corners.reshape(rows, cols, 2)
        spacing = float(min(np.linalg.norm(np.diff(c, axis=1), axis=2).min(),
                            np.linalg.norm(np.diff(c, axis=0), axis=2).min()))
        half = int(np.clip(0.4 * spacing, 2, 11))
        corners = cv2.cornerSubPix(g, corners, (half, half), (-1, -1), sub_criteria)
        image_points.append(corners.reshape(-1, 1, 2).astype(np.float32))

    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera([obj] * len(greys), image_points, size, None, None)
    rvecs = [np.asarray(r, dtype=float).reshape(3) for r in rvecs]
    tvecs = [np.asarray(t, dtype=float).reshape(3) for t in tvecs]
    per_view = []
    for ip, r, t in zip(image_points, rvecs, tvecs):
        proj, _ = cv2.projectPoints(obj, r.reshape(3, 1), t.reshape(3, 1), K, dist)
        per_view.append(float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - ip.reshape(-1, 2)) ** 2, axis=1)))))
    return Calibration(K=np.asarray(K, dtype=float), dist=np.asarray(dist, dtype=float).reshape(-1), rms=float(rms),
                       rvecs=rvecs, tvecs=tvecs, image_size=size,
                       image_points=[ip.reshape(-1, 2).astype(float) for ip in image_points],
                       per_view_rms=np.array(per_view))
