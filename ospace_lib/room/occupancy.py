"""Where people stand: occupancy counts on a floor grid, never-visited floor as map items, and
Cocktail Party's overhead map drawn from its training frames.
"""

from __future__ import annotations

import math

import numpy as np

from ..validation import check_extent, check_points, check_positive
from .map import Room, RoomItem

__all__ = ["occupancy_counts", "occupancy_items", "cocktail_party_room"]


def _grid(extent, cell):
    xmin, ymin, xmax, ymax = check_extent(extent)
    cell = check_positive(cell, "cell")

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
    pos = check_points(positions, "positions")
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
            xys.append(check_points(f.xy, f"train_frames[{k}].xy"))
        except ValueError as e:
            raise ValueError(str(e)) from None
    positions = np.concatenate(xys)
    room = Room.walled(extent, wall_thickness)
    return room.with_items(*occupancy_items(positions, room.extent, cell, min_count))
