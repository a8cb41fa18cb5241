"""Checkerboard calibration: synthetic board views rendered through a camera, and OpenCV's
calibration recovering the camera from them.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import cv2
import numpy as np

from ..validation import check_positive
from .camera import _UNDISTORT_CRITERIA, Camera, _grey_or_colour

__all__ = ["board_points", "CheckerboardViews", "render_checkerboard_views", "Calibration", "calibrate_camera"]


def _check_pattern(pattern_size, square):
    try:
        cols, rows = (int(v) for v in pattern_size)
        ok = all(float(v) == int(v) for v in pattern_size)
    except (TypeError, ValueError):
        raise ValueError(f"pattern_size must be (columns, rows) of inner corners, got {pattern_size!r}") from None
    if not ok or cols < 3 or rows < 3:
        raise ValueError(f"pattern_size must be two integers >= 3 (inner corners), got {pattern_size!r}")
    return (cols, rows), check_positive(square, "square")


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
