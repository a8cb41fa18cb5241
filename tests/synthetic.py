"""A tiny synthetic dataset, written at test time in both on-disk formats the loaders read.

Seven people (ids 3, 7, 11, 12, 20, 21, 35, not 0..6 on purpose) in an 8 m x 8 m room,
six frames: five annotated with known groups and one without annotation. Every group is
obvious: its members stand on a circle of radius :data:`RADIUS` (0.7 m, the Cocktail
Party GCFF stride) around the group's o-space centre, facing it, and groups are at least
3 m apart; singletons stand 2 m or more from anyone, facing away from everyone.

The scenes are fixed; only a small jitter (a few centimetres, a few hundredths of a
radian) comes from ``numpy.random.default_rng(seed)``, so the same seed writes the same
bytes. Positions are whole centimetres, so the GCFF copy (centimetres) and the DS_utils
copy (metres) hold the same positions exactly. Some orientations are written one turn
off (``+ 2 pi`` or ``- 2 pi``, still radians) so the loaders' wrapping to (-pi, pi] is
exercised; none is a whole number, so nothing looks like degrees.

:func:`write_synthetic` writes both copies and returns a :class:`Synthetic` holding the
folders and the truth the loaders must give back. The file names (``features.mat``,
``features.txt``, ...) are the loaders' own; nothing here is committed as a data file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["RADIUS", "EXTENT", "STRIDE", "MDL", "IDS", "SCENES", "SynthFrame", "Synthetic",
           "make_frames", "write_gcff", "write_dsutils", "write_synthetic"]

#: Distance from a group member to the group's o-space centre (metres).
RADIUS = 0.7
#: The room, ``(xmin, ymin, xmax, ymax)`` in metres (written as the GCFF ``FoV``).
EXTENT = (0.0, 0.0, 8.0, 8.0)
#: The GCFF parameters written to ``settings_gc.mat`` (metres and square metres).
STRIDE, MDL = 0.7, 3.0
#: Everyone's id, in the order the files list them.
IDS = (3, 7, 11, 12, 20, 21, 35)

# One entry a frame: (timestamp, annotated, groups, where each group's centre is and
# where each singleton stands). Groups of two or more are placed on a circle around the
# centre; singletons face away from the room's middle.
SCENES = (
    (101, True, [((3, 7), (2.0, 2.0)), ((11, 12, 20), (6.0, 2.0)), ((21,), (2.0, 6.5)), ((35,), (6.5, 6.5))]),
    (102, True, [((3, 7, 11), (2.0, 2.0)), ((12, 20), (6.0, 6.0)), ((21,), (6.5, 1.0)), ((35,), (1.0, 6.5))]),
    (103, True, [((3, 7, 11, 12), (2.5, 2.5)), ((20, 21), (6.0, 6.0)), ((35,), (6.8, 1.2))]),
    # nobody in a group: a circle of people 3 m from the middle, facing outwards
    (104, True, [((i,), (4.0 + 3.0 * np.cos(a), 4.0 + 3.0 * np.sin(a)))
                 for i, a in zip(IDS, np.linspace(0, 2 * np.pi, len(IDS), endpoint=False))]),
    # person 35 is not in this frame
    (105, True, [((3, 7), (1.5, 1.5)), ((11, 12), (6.0, 1.5)), ((20, 21), (4.0, 6.0))]),
    # features only, no annotation
    (106, False, [((3, 7), (2.0, 2.0)), ((11, 12, 20, 21), (5.5, 5.0)), ((35,), (1.0, 6.5))]),
)


@dataclass(frozen=True)
class SynthFrame:
    """One synthetic frame: what the files say and what the loaders must give back.

    Attributes
    ----------
    timestamp : int
    ids : ndarray of int, shape (P,)
    xy_cm : ndarray of int, shape (P, 2)
        Positions in whole centimetres (as the GCFF copy stores them).
    xy : ndarray of float, shape (P, 2)
        The same positions in metres, ``xy_cm / 100``.
    yaw : ndarray of float, shape (P,)
        The head orientations in radians, in (-pi, pi] (what a loader must return).
    yaw_raw : ndarray of float, shape (P,)
        The head orientations as written, some a turn off (``yaw +- 2 pi``).
    body_raw : ndarray of float, shape (P,)
        A second angle (the DS_utils "body" column), ``yaw_raw + 0.25``.
    groups : tuple of tuple of int, or None
        The true groups as tuples of ids, singletons included; None when not annotated.
    """

    timestamp: int
    ids: np.ndarray
    xy_cm: np.ndarray
    xy: np.ndarray
    yaw: np.ndarray
    yaw_raw: np.ndarray
    body_raw: np.ndarray
    groups: tuple | None

    @property
    def conversational_groups(self) -> list[tuple[int, ...]]:
        """The true groups of two or more (the ones the metric counts)."""
        return [g for g in self.groups or () if len(g) >= 2]


@dataclass(frozen=True)
class Synthetic:
    """Both written copies of the synthetic dataset and its truth.

    Attributes
    ----------
    gcff, dsutils : Path
        The folders holding the GCFF ``.mat`` copy and the DS_utils text copy.
    frames : list of SynthFrame
        Every frame, in time order (:attr:`annotated` for the annotated ones).
    extent : tuple
    stride, mdl : float
    seed : int
    """

    gcff: Path
    dsutils: Path
    frames: list
    extent: tuple = EXTENT
    stride: float = STRIDE
    mdl: float = MDL
    seed: int = 0

    @property
    def annotated(self) -> list:
        return [f for f in self.frames if f.groups is not None]


def _wrap(a):
    w = np.mod(np.asarray(a, float) + np.pi, 2 * np.pi) - np.pi
    return np.where(w <= -np.pi, w + 2 * np.pi, w)


def make_frames(seed: int = 0) -> list[SynthFrame]:
    """The synthetic frames (see the module docstring), jittered by ``default_rng(seed)``.

    Parameters
    ----------
    seed : int, default 0

    Returns
    -------
    list of SynthFrame
        In time order; people in each frame in the order of :data:`IDS`.
    """
    rng = np.random.default_rng(seed)
    middle = np.array([(EXTENT[0] + EXTENT[2]) / 2, (EXTENT[1] + EXTENT[3]) / 2])
    out = []
    for ts, annotated, layout in SCENES:
        pos, face = {}, {}
        for members, centre in layout:
            c = np.asarray(centre, float)
            if len(members) == 1:
                away = c - middle
                angle = np.arctan2(away[1], away[0]) if np.any(away) else 0.0
                pos[members[0]], face[members[0]] = c, angle
                continue
            start = rng.uniform(0, 2 * np.pi)
            for k, m in enumerate(members):
                a = start + 2 * np.pi * k / len(members)
                p = c + RADIUS * np.array([np.cos(a), np.sin(a)])
                pos[m], face[m] = p, a + np.pi  # facing the centre
        ids = np.array([i for i in IDS if i in pos], dtype=np.int64)
        xy_m = np.array([pos[i] for i in ids]) + rng.uniform(-0.03, 0.03, (len(ids), 2))
        xy_cm = np.round(xy_m * 100).astype(np.int64)
        yaw = _wrap(np.array([face[i] for i in ids]) + rng.uniform(-0.05, 0.05, len(ids)))
        turns = np.array([(-1, 0, 1)[k % 3] for k in range(len(ids))])  # a turn off for some
        yaw_raw = yaw + 2 * np.pi * turns
        groups = tuple(tuple(members) for members, _ in layout) if annotated else None
        out.append(SynthFrame(timestamp=ts, ids=ids, xy_cm=xy_cm, xy=xy_cm / 100.0, yaw=yaw,
                              yaw_raw=yaw_raw, body_raw=yaw_raw + 0.25, groups=groups))
    return out


def write_gcff(folder, frames) -> Path:
    """Write ``features.mat``, ``groundtruth.mat`` and ``settings_gc.mat`` (centimetres).

    The variables are the ones GCFF's own files hold: ``features`` (a cell array, one
    ``N x 4`` matrix ``[id x y orientation]`` a frame), ``timestamp`` and ``FoV`` in
    ``features.mat``; ``GTgroups`` (a cell a frame, a row of ids a group) and
    ``GTtimestamp`` in ``groundtruth.mat``; ``stride`` (cm) and ``mdl`` (cm²) in
    ``settings_gc.mat``.

    Parameters
    ----------
    folder : path
        Created if missing.
    frames : list of SynthFrame

    Returns
    -------
    Path
        ``folder``.
    """
    import scipy.io

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    feats = np.empty((1, len(frames)), dtype=object)
    for k, f in enumerate(frames):
        feats[0, k] = np.column_stack([f.ids, f.xy_cm, f.yaw_raw]).astype(float)
    annotated = [f for f in frames if f.groups is not None]
    gt = np.empty((1, len(annotated)), dtype=object)
    for k, f in enumerate(annotated):
        cell = np.empty((1, len(f.groups)), dtype=object)
        for j, g in enumerate(f.groups):
            cell[0, j] = np.asarray([g], dtype=float)
        gt[0, k] = cell
    fov = np.array([[v * 100 for v in EXTENT]], dtype=float)
    scipy.io.savemat(folder / "features.mat", {
        "features": feats, "timestamp": np.array([[f.timestamp for f in frames]], dtype=float), "FoV": fov})
    scipy.io.savemat(folder / "groundtruth.mat", {
        "GTgroups": gt, "GTtimestamp": np.array([[f.timestamp for f in annotated]], dtype=float)})
    scipy.io.savemat(folder / "settings_gc.mat", {
        "stride": np.array([[STRIDE * 100]]), "mdl": np.array([[MDL * 100**2]])})
    return folder


def write_dsutils(folder, frames) -> Path:
    """Write ``features.txt`` and ``group_names.txt`` (metres, two angles a person).

    ``features.txt``: a line a frame, ``timestamp ID_003 x y head body ID_007 ...``;
    ``group_names.txt``: a line an annotated frame, ``timestamp < ID_003 ID_007 > < ID_011 > ...``
    (singletons too).

    Parameters
    ----------
    folder : path
        Created if missing.
    frames : list of SynthFrame

    Returns
    -------
    Path
        ``folder``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines, glines = [], []
    for f in frames:
        people = [f"ID_{i:03d} {x!r} {y!r} {h!r} {b!r}"
                  for i, (x, y), h, b in zip(f.ids.tolist(), f.xy.tolist(), f.yaw_raw.tolist(), f.body_raw.tolist())]
        lines.append(f"{f.timestamp} " + " ".join(people))
        if f.groups is not None:
            glines.append(f"{f.timestamp} " + " ".join("< " + " ".join(f"ID_{m:03d}" for m in g) + " >"
                                                       for g in f.groups))
    (folder / "features.txt").write_text("\n".join(lines) + "\n")
    (folder / "group_names.txt").write_text("\n".join(glines) + "\n")
    return folder


def write_synthetic(root, seed: int = 0) -> Synthetic:
    """Write both copies under ``root`` (``root/gcff/Synthetic``, ``root/dsutils/Synthetic``).

    Parameters
    ----------
    root : path
        A fresh folder (a test's ``tmp_path``).
    seed : int, default 0
        The jitter's seed.

    Returns
    -------
    Synthetic
    """
    root = Path(root)
    frames = make_frames(seed)
    return Synthetic(gcff=write_gcff(root / "gcff" / "Synthetic", frames),
                     dsutils=write_dsutils(root / "dsutils" / "Synthetic", frames),
                     frames=frames, seed=seed)
