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

from .map import DRAW_ORDER, KINDS, PALETTE, Room, RoomItem, map_pixel_to_floor, map_shape, polygon_mask, render_map
from .occupancy import cocktail_party_room, occupancy_counts, occupancy_items
from .camera import Camera, render_camera_view
from .calibration import Calibration, CheckerboardViews, board_points, calibrate_camera, render_checkerboard_views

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
