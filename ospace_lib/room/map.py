"""Room layouts and their overhead maps: :class:`Room`, :class:`RoomItem`, :func:`render_map`.

Map pixels: an overhead map of ``extent = (xmin, ymin, xmax, ymax)`` at ``ppm`` pixels per
metre has ``round(height * ppm)`` rows and ``round(width * ppm)`` columns; **row 0 is the
smallest y** (show it with ``plt.imshow(img, origin="lower", ...)``). A pixel belongs to a
polygon when its centre does (even-odd rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..validation import check_extent, check_points, check_positive

__all__ = ["KINDS", "PALETTE", "DRAW_ORDER", "RoomItem", "Room", "map_shape", "map_pixel_to_floor", "polygon_mask", "render_map"]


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
        p = check_points(self.polygon, "polygon").copy()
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
        xmin, ymin, xmax, ymax = check_extent(extent)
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
        object.__setattr__(self, "extent", check_extent(self.extent))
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
        xmin, ymin, xmax, ymax = check_extent(extent)
        t = check_positive(thickness, "thickness")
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
    xmin, ymin, xmax, ymax = check_extent(extent)
    ppm = check_positive(px_per_m, "px_per_m")
    h, w = int(round((ymax - ymin) * ppm)), int(round((xmax - xmin) * ppm))
    if h < 1 or w < 1:
        raise ValueError(f"a {xmax - xmin} x {ymax - ymin} m extent at {ppm} px/m gives an empty map ({h} x {w})")
    return h, w


def map_pixel_to_floor(extent, px_per_m: float = 32) -> np.ndarray:
    """The 3x3 matrix taking map pixel ``(c, r, 1)`` to floor ``(x, y, 1)`` (pixel centres).

    ``x = xmin + (c + 0.5) / ppm`` and ``y = ymin + (r + 0.5) / ppm``.
    """
    xmin, ymin, _, _ = check_extent(extent)
    ppm = check_positive(px_per_m, "px_per_m")
    return np.array([[1 / ppm, 0, xmin + 0.5 / ppm], [0, 1 / ppm, ymin + 0.5 / ppm], [0, 0, 1.0]])


def polygon_mask(polygon, extent, px_per_m: float = 32) -> np.ndarray:
    """Boolean ``(H, W)`` mask of the map pixels whose centres lie inside ``polygon``.

    Even-odd rule on pixel centres ``(xmin + (c+0.5)/ppm, ymin + (r+0.5)/ppm)``; a centre
    on an edge (within 1e-9 m) counts as inside, so the mask of a mirrored polygon is the
    mirrored mask. A rectangle whose edges lie on the pixel grid covers exactly the
    pixels inside it.
    """
    p = check_points(polygon, "polygon")
    if len(p) < 3:
        raise ValueError(f"a polygon needs at least 3 vertices, got {len(p)}")
    xmin, ymin, _, _ = check_extent(extent)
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
