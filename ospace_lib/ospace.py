"""O-spaces: the centres of conversational groups, and the heatmap the network learns.

Each person's transactional-segment point is ``position + D * (cos yaw, sin yaw)``; a
group's o-space centre minimises the summed squared distance to its members' points,
i.e. is their mean (Vázquez et al. 2015). The heatmap cuts the room into square cells
(0.5 m) and holds, in each cell, the maximum over o-spaces of
``exp(-d^2 / (2 sigma^2))``, ``d`` the distance from the cell centre to the o-space.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .validation import check_positions

__all__ = ["Grid", "transactional_points", "ospace_centres", "heatmap", "frame_heatmap", "fit_stride",
           "person_targets", "scene_offset", "extent_holding"]


@dataclass(frozen=True)
class Grid:
    """Square cells over a floor rectangle, centred on it, row 0 at the smallest y.

    ``nx = ceil(width / cell)``, ``ny = ceil(height / cell)``; when the room is not a whole
    number of cells the grid overhangs it equally on both sides, so that flipping the
    room flips the grid exactly. Heatmaps are ``(ny, nx)`` arrays.
    """

    extent: tuple
    cell: float = 0.5

    def __post_init__(self):
        x0, y0, x1, y1 = map(float, self.extent)
        if not (np.isfinite([x0, y0, x1, y1]).all() and x1 > x0 and y1 > y0 and self.cell > 0):
            raise ValueError(f"bad grid extent {self.extent} or cell {self.cell}")
        object.__setattr__(self, "extent", (x0, y0, x1, y1))

    @property
    def shape(self) -> tuple[int, int]:
        x0, y0, x1, y1 = self.extent
        return (int(np.ceil((y1 - y0) / self.cell - 1e-9)), int(np.ceil((x1 - x0) / self.cell - 1e-9)))

    @property
    def n_cells(self) -> int:
        ny, nx = self.shape
        return ny * nx

    @property
    def origin(self) -> np.ndarray:
        """Floor point of the grid's lower-left corner."""
        x0, y0, x1, y1 = self.extent
        ny, nx = self.shape
        return np.array([(x0 + x1 - nx * self.cell) / 2, (y0 + y1 - ny * self.cell) / 2])

    def centres(self) -> np.ndarray:
        """Cell centres, shape (ny, nx, 2), metres."""
        ny, nx = self.shape
        ox, oy = self.origin
        xs = ox + (np.arange(nx) + 0.5) * self.cell
        ys = oy + (np.arange(ny) + 0.5) * self.cell
        return np.stack(np.meshgrid(xs, ys), axis=-1)

    def to_floor(self, rc) -> np.ndarray:
        """(row, col) positions (may be fractional) to floor points."""
        rc = np.asarray(rc, dtype=float).reshape(-1, 2)
        return self.origin + (rc[:, ::-1] + 0.5) * self.cell

    def beyond(self, xy) -> np.ndarray:
        """How far (m) each floor point ``xy`` (P, 2) lies outside the grid's cells: 0 on
        the grid, else the distance past its nearest edge along x or y, whichever is more."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        left, right, bottom, top = self.plot_extent()
        over = np.stack([left - xy[:, 0], xy[:, 0] - right, bottom - xy[:, 1], xy[:, 1] - top], axis=-1)
        return np.maximum(over.max(-1), 0.0) if len(xy) else np.zeros(0)

    def plot_extent(self) -> tuple:
        """``(left, right, bottom, top)`` for ``imshow(..., origin='lower')``."""
        ny, nx = self.shape
        ox, oy = self.origin
        return (ox, ox + nx * self.cell, oy, oy + ny * self.cell)


def extent_holding(extent, frames, margin: float = 0.5) -> tuple:
    """``extent`` grown on each side where someone in ``frames`` stands outside it, to
    ``margin`` metres past the farthest of them: the floor a heatmap of these frames must
    cover when a file's field of view misses some of its people. Unchanged when everyone
    stands inside it."""
    x0, y0, x1, y1 = map(float, extent)
    xy = [np.asarray(f.xy, float).reshape(-1, 2) for f in frames]
    xy = np.concatenate(xy) if xy else np.zeros((0, 2))
    if len(xy):
        lo, hi = xy.min(0), xy.max(0)
        x0 = lo[0] - margin if lo[0] < x0 else x0
        y0 = lo[1] - margin if lo[1] < y0 else y0
        x1 = hi[0] + margin if hi[0] > x1 else x1
        y1 = hi[1] + margin if hi[1] > y1 else y1
    return (float(x0), float(y0), float(x1), float(y1))


def transactional_points(xy, yaw, D: float) -> np.ndarray:
    """``xy + D * (cos yaw, sin yaw)`` for each person, shape (P, 2)."""
    xy, yaw = check_positions(xy, yaw)
    return xy + D * np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)


def ospace_centres(frame, D: float) -> tuple[list, np.ndarray]:
    """True o-space centres of a frame's conversational groups.

    Returns ``(groups, centres)``: the groups of two or more (as annotated) and a
    ``(G, 2)`` array, each the mean of its present members' transactional points.
    Members without features in the frame are left out of the mean.
    """
    pts = transactional_points(frame.xy, frame.yaw, D)
    pos = {int(i): k for k, i in enumerate(frame.ids)}
    groups, centres = [], []
    for g in frame.conversational_groups:
        idx = [pos[m] for m in g if m in pos]
        if idx:
            groups.append(g)
            centres.append(pts[idx].mean(axis=0))
    return groups, np.asarray(centres, dtype=float).reshape(-1, 2)


def heatmap(centres, grid: Grid, sigma: float = 0.5) -> np.ndarray:
    """Max over o-spaces of a Gaussian of width ``sigma`` at each cell centre, (ny, nx)."""
    if sigma <= 0:
        raise ValueError("sigma must be positive")
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    c = grid.centres()
    if len(centres) == 0:
        return np.zeros(grid.shape, dtype=np.float32)
    d2 = ((c[:, :, None, :] - centres[None, None]) ** 2).sum(-1)
    return np.exp(-d2 / (2 * sigma**2)).max(axis=-1).astype(np.float32)


def frame_heatmap(frame, grid: Grid, D: float, sigma: float = 0.5) -> np.ndarray:
    """The ground-truth heatmap of one annotated frame."""
    return heatmap(ospace_centres(frame, D)[1], grid, sigma)


def fit_stride(frames: Sequence, D: float) -> float:
    """The stride ``s`` that best predicts true o-space centres from one person.

    Least squares over every grouped person: minimise
    ``sum ||xy_i + s u_i - c_g(i)||^2`` with ``u_i`` the unit facing vector and ``c_g``
    the true centre (computed with stride ``D``): ``s = mean(u_i . (c_g - xy_i))``.
    """
    num, cnt = 0.0, 0
    for f in frames:
        groups, centres = ospace_centres(f, D)
        pos = {int(i): k for k, i in enumerate(f.ids)}
        for g, c in zip(groups, centres):
            for m in g:
                if m in pos:
                    k = pos[m]
                    u = np.array([np.cos(f.yaw[k]), np.sin(f.yaw[k])])
                    num += float(u @ (c - f.xy[k]))
                    cnt += 1
    if cnt == 0:
        raise ValueError("no grouped people to fit a stride on")
    return num / cnt


def person_targets(frame, D: float) -> tuple[np.ndarray, np.ndarray]:
    """Per person: the offset (P, 2) from their position to their group's o-space centre,
    and whether they are in a conversational group (P,) (offset 0 for those who are not)."""
    groups, centres = ospace_centres(frame, D)
    pos = {int(i): k for k, i in enumerate(frame.ids)}
    off = np.zeros((frame.n_people, 2))
    grouped = np.zeros(frame.n_people, dtype=bool)
    for g, c in zip(groups, centres):
        for m in g:
            if m in pos:
                off[pos[m]] = c - frame.xy[pos[m]]
                grouped[pos[m]] = True
    return off, grouped


def scene_offset(xy, canvas: float) -> np.ndarray:
    """The shift that puts the middle of the people's bounding box at the canvas centre.

    Raises ValueError when the people do not fit on the canvas.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    if len(xy) == 0:
        return np.zeros(2)
    lo, hi = xy.min(0), xy.max(0)
    if np.any(hi - lo > canvas - 1.0):
        raise ValueError(f"the people span {np.round(hi - lo, 1).tolist()} m, more than the "
                         f"{canvas:g} m canvas (less a 0.5 m margin each side) of this detector; run it on each "
                         "neighbourhood (ospace_lib.neighbourhoods.predict_by_neighbourhood), or use the pair "
                         "detector (ospace_lib.pretrained()), which takes rooms of any size")
    return canvas / 2 - (lo + hi) / 2
