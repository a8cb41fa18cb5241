"""A calibrated pinhole camera (OpenCV's distortion model) and the floor it sees.

Cameras follow OpenCV: ``rvec``, ``tvec`` map world to camera coordinates
(``X_cam = R X_world + t``), the camera looks along its ``+z``, image ``u`` to the right
and ``v`` down. The floor homography is ``H = K [r1 r2 t]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..validation import check_image_size, check_points
from .map import map_pixel_to_floor, map_shape

__all__ = ["Camera", "render_camera_view"]


# undistortPoints runs a fixed 5 iterations by default; iterate to convergence instead.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)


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
        object.__setattr__(self, "image_size", check_image_size(self.image_size))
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
        p = check_points(points3d, "points3d", 3)
        return p @ self.R[2] + self.tvec[2]

    def project(self, points3d) -> np.ndarray:
        """Pixels ``(N, 2)`` of world points ``(N, 3)`` (``cv2.projectPoints``, distortion included).

        Points at or behind the camera plane have no image and come back as NaN.
        """
        p = check_points(points3d, "points3d", 3)
        if len(p) == 0:
            return np.zeros((0, 2))
        uv, _ = cv2.projectPoints(p.reshape(-1, 1, 3), self.rvec.reshape(3, 1), self.tvec.reshape(3, 1),
                                  self.K, self.dist)
        uv = uv.reshape(-1, 2).astype(float)
        uv[self.depth(p) <= 0] = np.nan
        return uv

    def project_floor(self, xy) -> np.ndarray:
        """Pixels ``(N, 2)`` of floor points ``(N, 2)`` metres, i.e. of ``(x, y, 0)``."""
        p = check_points(xy, "xy")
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
        p = check_points(uv, "uv")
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
