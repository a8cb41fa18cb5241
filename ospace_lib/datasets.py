"""Annotated f-formation datasets: frames of people and their conversational groups.

Two on-disk formats are read, chosen by what a folder holds:

* GCFF ``.mat`` files (``features.mat``, ``groundtruth.mat``, ``settings_gc.mat``),
  positions in centimetres;
* DS_utils text files (``features.txt``, ``group_names.txt``), positions in metres.

Inside the library everything is metres and radians, angles wrapped to (-pi, pi].
Every problem with a file is a :class:`DatasetError` that names the file and the frame
or line; nothing is dropped silently. A file whose numbers look like the wrong unit
(centimetres where metres are expected, degrees for radians) loads, with one
:class:`~ospace_lib.validation.UnitsWarning` for the file that names the fix.
"""

from __future__ import annotations

import io
import os
import re
import warnings
from dataclasses import InitVar, dataclass, field
from decimal import Decimal
from typing import ClassVar
from pathlib import Path
from typing import Sequence

import numpy as np

from .validation import (MAX_POSITION, UNIT_FIXES, UnitsWarning, _stacklevel_outside_library, check_groups, check_ids,
                         check_positions, timestamp_value, units_problems, wrap_angle)

__all__ = [
    "DatasetError",
    "NoAnnotationsError",
    "Frame",
    "check_positions",
    "check_ids",
    "UnitsWarning",
    "Dataset",
    "KNOWN_DATASETS",
    "load_dataset",
    "find_dataset",
    "data_roots",
    "wrap_angle",
    "seq_split",
    "sequential_folds",
    "SPLITS",
]

CM_PER_M = 100.0

#: Dataset names accepted by :func:`find_dataset`, and where each lives under a data root.
KNOWN_DATASETS = {
    "CocktailParty": "gcff/CocktailParty",
    "CoffeeBreak/Seq1": "gcff/CoffeeBreak/Seq1",
    "CoffeeBreak/Seq2": "gcff/CoffeeBreak/Seq2",
    "SALSA": "dsutils/SALSA",
}


#: The files of a recording's folder that the loaders read (GCFF's ``.mat`` files, DS_utils' text files).
SOURCE_FILES = ("features.mat", "groundtruth.mat", "settings_gc.mat", "features.txt", "group_names.txt")


class DatasetError(ValueError):
    """A dataset file is missing, malformed or inconsistent (the message says where)."""


class NoAnnotationsError(DatasetError):
    """A recording without annotated groups, asked for its annotated frames.

    ``no_groups`` is the problem alone (which file, which frames), for a caller whose own
    advice differs from loading with ``annotated_only=False`` (scoring needs the groups)."""

    def __init__(self, message, no_groups):
        super().__init__(message)
        self.no_groups = no_groups


@dataclass(frozen=True, eq=False)
class Frame:
    """One annotated moment: who stands where, facing where, and (if known) the groups.

    Parameters
    ----------
    timestamp : int, float or str
        The frame's timestamp exactly as the file spells it (used to match predictions).
    ids : array_like of int, shape (P,)
        One distinct integer a person; whole-number floats (``3.0``) are accepted and
        stored as int64 (:func:`~ospace_lib.validation.check_ids`).
    xy : array_like of float, shape (P, 2)
        Floor positions in metres.
    yaw : array_like of float, shape (P,)
        Orientations in radians; stored wrapped to (-pi, pi].
    groups : tuple of tuple of int, or None
        True groups as tuples of ids, singletons included; None when not annotated.
    check_units : bool, default True
        Warn (:class:`~ospace_lib.validation.UnitsWarning`) when the positions look like
        centimetres or the orientations like degrees. Not stored; the file loaders turn
        it off and warn once per file instead.

    Raises
    ------
    ValueError
        Naming the timestamp, when the positions or orientations are not finite numbers
        of shapes (P, 2) and (P,), the ids are not P distinct integers, or the groups are
        not groups of whole-number ids with no one in two
        (:func:`~ospace_lib.validation.check_groups`).
    """

    timestamp: object
    ids: np.ndarray
    xy: np.ndarray
    yaw: np.ndarray
    groups: tuple | None = None
    check_units: InitVar[bool] = True
    #: Its units were checked (or the check waived) when it was built: detectors do not warn again.
    units_checked: ClassVar[bool] = True

    def __post_init__(self, check_units):
        where = f"frame {self.timestamp!r}"
        t = timestamp_value(self.timestamp)
        if t is not None and not t.is_finite():      # a NaN matches no frame and writes no JSON
            raise ValueError(f"{where}: the timestamp is not a finite number")
        # the raw yaw is checked (units included) before it is wrapped: 270 degrees wrapped
        # to radians would no longer look like degrees
        try:
            xy, yaw = check_positions(self.xy, self.yaw, where=where, check_units=check_units)
            ids = check_ids(self.ids, len(xy))
            groups = None if self.groups is None else check_groups(self.groups)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
        object.__setattr__(self, "groups", groups)
        object.__setattr__(self, "ids", ids)
        # a copy: a robot that refills one buffer every frame must not change the frames it built
        object.__setattr__(self, "xy", np.array(xy, dtype=float))
        object.__setattr__(self, "yaw", wrap_angle(yaw))

    @property
    def n_people(self) -> int:
        return len(self.ids)

    @property
    def annotated(self) -> bool:
        return self.groups is not None

    @property
    def conversational_groups(self) -> list[tuple[int, ...]]:
        """True groups of two or more people (the ones the metric counts)."""
        if self.groups is None:
            return []
        return [g for g in self.groups if len(g) >= 2]

    def replace(self, *, check_units: bool = True, **changes) -> "Frame":
        """A copy of the frame with some fields changed (``check_units``: as for the
        constructor; ``False`` where the change cannot alter the units, a shift or a flip)."""
        kw = dict(timestamp=self.timestamp, ids=self.ids, xy=self.xy, yaw=self.yaw, groups=self.groups)
        kw.update(changes)
        return Frame(**kw, check_units=check_units)

    def group_labels(self) -> np.ndarray:
        """Per-person group index (position in ``groups``), -1 for people in no group.

        Annotated members with no features in the frame are skipped.
        """
        lab = np.full(self.n_people, -1, dtype=int)
        pos = {int(i): k for k, i in enumerate(self.ids)}
        for g, members in enumerate(self.groups or ()):
            for m in members:
                if int(m) in pos:
                    lab[pos[int(m)]] = g
        return lab

    def __repr__(self):
        ng = "?" if self.groups is None else len(self.conversational_groups)
        return f"Frame(timestamp={self.timestamp!r}, people={self.n_people}, groups={ng})"


@dataclass(eq=False)
class Dataset:
    """A sequence of frames from one room.

    Attributes
    ----------
    name : str
    frames : list of Frame
        In time order.
    extent : tuple (xmin, ymin, xmax, ymax)
        The observed floor rectangle in metres.
    extent_source : str
        ``"FoV"`` when the files give it, ``"data"`` when derived from the positions.
    stride, mdl : float or None
        The published GCFF parameters, in metres and square metres, when the files have
        them (``settings_gc.mat``).
    path : Path
        The folder the dataset was read from.
    units : str
        The unit of the source files' positions: ``"cm"`` for GCFF's ``.mat`` files,
        ``"m"`` for DS_utils' text files. The frames and the extent are in metres either way.
    notes : list of str
        Oddities of the files that were kept as published (for example annotated group
        members with no features in that frame).
    """

    name: str
    frames: list
    extent: tuple
    extent_source: str = "data"
    stride: float | None = None
    mdl: float | None = None
    path: Path | None = None
    units: str = "m"
    notes: list = field(default_factory=list)

    def notes_line(self) -> str | None:
        """The first of :attr:`notes` and how many there are, in one line (None without
        notes): what the command line prints after a command that read this dataset."""
        if not self.notes:
            return None
        more = f" (and {len(self.notes) - 1} more notes: Dataset.notes lists them)" if len(self.notes) > 1 else ""
        return f"note: {self.notes[0]}{more}"

    def source_files(self) -> list:
        """The files in :attr:`path` that a loader reads (those that exist): what a
        command's output must not replace."""
        if self.path is None or not Path(self.path).is_dir():
            return []
        return [Path(self.path) / n for n in SOURCE_FILES if (Path(self.path) / n).is_file()]

    def __len__(self):
        return len(self.frames)

    def __getitem__(self, k):
        return self.frames[k]

    def __iter__(self):
        return iter(self.frames)

    @property
    def width(self) -> float:
        return self.extent[2] - self.extent[0]

    @property
    def height(self) -> float:
        return self.extent[3] - self.extent[1]

    def subset(self, sl: slice, name: str | None = None) -> "Dataset":
        """The same dataset restricted to ``frames[sl]``."""
        return Dataset(
            name=name or self.name, frames=list(self.frames[sl]), extent=self.extent,
            extent_source=self.extent_source, stride=self.stride, mdl=self.mdl,
            path=self.path, units=self.units, notes=self.notes,
        )

    def __repr__(self):
        return f"Dataset({self.name!r}, frames={len(self.frames)}, extent={self.extent})"


# --------------------------------------------------------------------------------------
# validation shared by both formats


def _check_ids(src, where, ids):
    """:func:`check_ids` with the file and the frame (or line) in its message."""
    try:
        return check_ids(ids)
    except ValueError as e:
        raise DatasetError(f"{src}: {where}: {e}") from None


def _check_frame(src, where, ids, xy, yaw):
    if not (np.all(np.isfinite(xy)) and np.all(np.isfinite(yaw))):
        bad = ids[~(np.isfinite(xy).all(axis=1) & np.isfinite(yaw))]
        raise DatasetError(f"{src}: {where}: non-finite position or orientation for id(s) {bad.tolist()}")
    far = (np.abs(xy) > MAX_POSITION).any(axis=1) | (np.abs(yaw) > MAX_POSITION)
    if far.any():
        raise DatasetError(f"{src}: {where}: position or orientation beyond {MAX_POSITION:g} for id(s) "
                           f"{ids[far].tolist()} (map coordinates: subtract a local origin near the people first)")
    _check_ids(src, where, ids)


class _UnitsTally:
    """Frames of one file whose numbers look like the wrong unit, reported in one warning
    a problem (instead of one a frame) by :meth:`warn`."""

    def __init__(self, src):
        self.src, self.n, self.hits = src, 0, {}

    def add(self, where, xy, yaw):
        self.n += 1
        for kind in units_problems(xy, yaw):
            first, count = self.hits.get(kind, (where, 0))
            self.hits[kind] = (first, count + 1)

    def warn(self):
        for kind, (first, count) in self.hits.items():
            warnings.warn(f"{self.src}: {UNIT_FIXES[kind]} ({count} of {self.n} frames look so, the first "
                          f"{first})", UnitsWarning, stacklevel=_stacklevel_outside_library())


#: In a GCFF ``.mat`` file read as centimetres, people a median less than this (metres)
#: from their nearest neighbour in most frames were most likely written in metres.
METRES_SUSPECT_M = 0.05


def _warn_if_metres(src, frames) -> None:
    """Warn (:class:`UnitsWarning`) when most frames of two people or more put them a
    median under :data:`METRES_SUSPECT_M` from their nearest neighbour: the ``.mat`` file
    holds metres, and read as centimetres everyone stands in one spot (one group). A
    majority, because a tracker's glitch can put two tracks on one person in a few frames
    (Cocktail Party's 25,052 tracked frames have some; none of its annotated ones)."""
    from .validation import _median_nearest_neighbour

    nn = [_median_nearest_neighbour(f.xy) for f in frames if f.n_people >= 2]
    close = sum(v < METRES_SUSPECT_M for v in nn)
    if nn and close > len(nn) / 2:
        warnings.warn(f"{src}: positions look like metres: multiply by 100 (a GCFF .mat file is read as "
                      f"centimetres; in {close} of {len(nn)} frames people stand a median under "
                      f"{METRES_SUSPECT_M * CM_PER_M:g} cm from their nearest neighbour)", UnitsWarning,
                      stacklevel=_stacklevel_outside_library())


def _check_groups(src, where, ids, groups, notes):
    """Check one frame's groups and return them, with two published oddities handled.

    * An annotated member with no features in that frame (Cocktail Party has a few) is
      kept in its group, as the published evaluation keeps it.
    * A singleton that repeats a member of a larger group (SALSA has three) is dropped:
      it adds nothing, and a person cannot be in two groups.

    Each is reported in ``notes``. A person in two groups of two or more is an error.
    """
    seen = {}
    for g in groups:
        if len(g) >= 2:
            for m in g:
                if g.count(m) > 1:
                    raise DatasetError(f"{src}: {where}: person {m} is listed twice in the group {list(g)}")
                if m in seen:
                    raise DatasetError(f"{src}: {where}: person {m} is in two groups")
                seen[m] = g
    out = []
    for g in groups:
        if len(g) == 1 and g[0] in seen:
            notes.append(f"{src.name}: {where}: singleton ({g[0]}) repeats a member of {seen[g[0]]}; dropped")
            continue
        if len(g) == 1:
            if g[0] in seen:
                raise DatasetError(f"{src}: {where}: person {g[0]} is in two groups")
            seen[g[0]] = g
        out.append(g)
    known = set(int(i) for i in ids)
    missing = [m for g in out for m in g if m not in known]
    if missing:
        notes.append(f"{src.name}: {where}: group member(s) {missing} have no features; kept")
    return tuple(out)


def _need_annotations(gpath: Path, fpath: Path, annotated_only: bool):
    """A folder without its ground-truth file is a recording without annotations: it
    loads only with ``annotated_only=False``; otherwise an error that says so."""
    if annotated_only and not gpath.is_file():
        what = f"{gpath}: file not found: without it the frames of {fpath.name} have no annotated groups"
        raise NoAnnotationsError(f"{what}; load them with annotated_only=False (command line: predict "
                                 "--all-frames, or track without --annotated-only)", what)


def _check_some_frames(frames, fpath: Path, gpath: Path, n_read: int, annotated_only: bool):
    """An error when a file gives no frame at all, or (``annotated_only``) none of its
    ``n_read`` frames is annotated, rather than an empty dataset nobody asked for."""
    if frames:
        return
    if not n_read:
        raise DatasetError(f"{fpath}: no frames in the file")
    if annotated_only:
        what = f"{gpath}: none of the {n_read} frames of {fpath.name} is annotated"
        raise NoAnnotationsError(f"{what}; load them with annotated_only=False (command line: predict "
                                 "--all-frames, or track without --annotated-only)", what)


def _extent_from_data(frames, cell=0.5, margin=0.5):
    pts = [f.xy for f in frames if f.n_people]
    if not pts:
        return (0.0, 0.0, cell, cell)
    a = np.concatenate(pts)
    lo = np.floor((a.min(axis=0) - margin) / cell) * cell
    hi = np.ceil((a.max(axis=0) + margin) / cell) * cell
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


# --------------------------------------------------------------------------------------
# GCFF .mat format


def _loadmat(path: Path, required: Sequence[str]):
    import scipy.io

    if not path.is_file():
        raise DatasetError(f"{path}: file not found")
    try:
        m = scipy.io.loadmat(str(path))
    except Exception as e:  # scipy raises several types for broken files
        raise DatasetError(f"{path}: not a readable MATLAB file ({type(e).__name__}: {e})") from None
    for k in required:
        if k not in m:
            have = sorted(x for x in m if not x.startswith("__"))
            raise DatasetError(f"{path}: variable {k!r} missing (file has {have})")
    return m


def _cell_list(path, name, v):
    v = np.asarray(v)
    if v.dtype != object:
        raise DatasetError(f"{path}: {name!r} must be a cell array, got {v.dtype} {v.shape}")
    return list(v.reshape(-1))


def _mat_scalar(path, name, x):
    """``name`` of ``path`` (a .mat) as one positive finite number, else a DatasetError."""
    x = np.asarray(x).reshape(-1)
    try:
        if x.size != 1:
            raise ValueError
        v = float(x[0].item())
    except (TypeError, ValueError):
        raise DatasetError(f"{path}: {name!r} must be one number, got {x.tolist()!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise DatasetError(f"{path}: {name!r} must be a positive finite number, got {v}")
    return int(v) if v.is_integer() else v


def _load_gcff(folder: Path, name: str, annotated_only: bool) -> Dataset:
    fpath, gpath = folder / "features.mat", folder / "groundtruth.mat"
    fm = _loadmat(fpath, ["features", "timestamp"])
    _need_annotations(gpath, fpath, annotated_only)
    feats = _cell_list(fpath, "features", fm["features"])
    ts = np.asarray(fm["timestamp"]).reshape(-1)
    if len(ts) != len(feats):
        raise DatasetError(f"{fpath}: {len(feats)} feature frames but {len(ts)} timestamps")
    if gpath.is_file():
        gm = _loadmat(gpath, ["GTgroups", "GTtimestamp"])
        gt = _cell_list(gpath, "GTgroups", gm["GTgroups"])
        gts = np.asarray(gm["GTtimestamp"]).reshape(-1)
    else:  # a recording without annotations (annotated_only=False)
        gt, gts = [], np.zeros(0)
    if len(gts) != len(gt):
        raise DatasetError(f"{gpath}: {len(gt)} annotated frames but {len(gts)} timestamps")

    index = {}
    for k, t in enumerate(ts.tolist()):
        if not isinstance(t, (int, float)) or not np.isfinite(t):
            raise DatasetError(f"{fpath}: frame {k + 1}: timestamp {t!r} is not a finite number")
        if t in index:
            raise DatasetError(f"{fpath}: frame {k + 1}: timestamp {t} appears twice")
        index[t] = k
    groups_at = {}
    for k, (t, cell) in enumerate(zip(gts.tolist(), gt)):
        where = f"annotated frame {k + 1} (timestamp {t})"
        if not isinstance(t, (int, float)) or not np.isfinite(t):
            raise DatasetError(f"{gpath}: annotated frame {k + 1}: timestamp {t!r} is not a finite number")
        if t not in index:
            raise DatasetError(f"{gpath}: {where}: no features with that timestamp in {fpath.name}")
        try:
            members = [np.asarray(g, dtype=float).reshape(-1) for g in np.asarray(cell, dtype=object).reshape(-1)]
        except (TypeError, ValueError) as e:
            raise DatasetError(f"{gpath}: {where}: groups are not lists of ids ({e})") from None
        bad = [float(m) for g in members for m in g if not (np.isfinite(m) and m == np.round(m) and abs(m) < 2**63)]
        if bad:
            raise DatasetError(f"{gpath}: {where}: person id {bad[0]!r} is not a whole number")
        groups = tuple(tuple(int(m) for m in g) for g in members)
        groups_at[t] = (groups, where)

    frames, notes, units = [], [], _UnitsTally(fpath)
    for k, (t, cell) in enumerate(zip(ts.tolist(), feats)):
        if annotated_only and t not in groups_at:
            continue
        where = f"frame {k + 1} (timestamp {t})"
        a = np.asarray(cell)
        if a.size == 0:
            a = np.zeros((0, 4))
        if a.dtype.kind in "cb":          # astype would drop an imaginary part, or read True as 1
            raise DatasetError(f"{fpath}: {where}: features are {'complex' if a.dtype.kind == 'c' else 'boolean'} "
                               "values, not real numbers")
        try:
            a = a.astype(float)
        except (TypeError, ValueError):
            raise DatasetError(f"{fpath}: {where}: features are not numeric") from None
        if a.ndim != 2 or a.shape[1] < 4:
            raise DatasetError(f"{fpath}: {where}: expected an N x 4 matrix [id x y orientation], got shape {a.shape}")
        ids = _check_ids(fpath, where, a[:, 0])
        xy = a[:, 1:3] / CM_PER_M
        yaw = a[:, 3]
        _check_frame(fpath, where, ids, xy, yaw)
        units.add(where, xy, yaw)
        groups = None
        if t in groups_at:
            groups, gwhere = groups_at[t]
            groups = _check_groups(gpath, gwhere, ids, groups, notes)
        frames.append(Frame(timestamp=t, ids=ids, xy=xy, yaw=yaw, groups=groups, check_units=False))
    _check_some_frames(frames, fpath, gpath, len(feats), annotated_only)
    units.warn()
    _warn_if_metres(fpath, frames)
    frames.sort(key=lambda f: f.timestamp)   # time order, as the text files' frames (timestamps are distinct)

    stride = mdl = None
    spath = folder / "settings_gc.mat"
    if spath.exists():
        sm = _loadmat(spath, ["stride", "mdl"])
        stride = _mat_scalar(spath, "stride", sm["stride"]) / CM_PER_M
        mdl = _mat_scalar(spath, "mdl", sm["mdl"]) / CM_PER_M**2
    if "FoV" in fm:
        fov = np.asarray(fm["FoV"], dtype=float).reshape(-1)
        if fov.size != 4 or not np.all(np.isfinite(fov)) or fov[2] <= fov[0] or fov[3] <= fov[1]:
            raise DatasetError(f"{fpath}: FoV must be [xmin ymin xmax ymax], got {fov.tolist()}")
        extent, source = tuple(float(v) / CM_PER_M for v in fov), "FoV"
    else:
        extent, source = _extent_from_data(frames), "data"
    return Dataset(name=name, frames=frames, extent=extent, extent_source=source,
                   stride=stride, mdl=mdl, path=folder, units="cm", notes=notes)


# --------------------------------------------------------------------------------------
# DS_utils text format

_ID = re.compile(r"^ID_(\d+)$")


def _parse_id(tok, src, where):
    m = _ID.match(tok)
    if not m:
        raise DatasetError(f"{src}: {where}: expected a person id like ID_001, got {tok!r}")
    v = int(m.group(1))
    if v > np.iinfo(np.int64).max:
        raise DatasetError(f"{src}: {where}: person id {tok!r} is too large (ids must fit in 64 bits)")
    return v


def _parse_float(tok, src, where, what):
    # Python's float() also reads "3_5" as 35 and non-ASCII digits: a file's number is plain ASCII
    try:
        if "_" in tok or not tok.isascii():
            raise ValueError
        return float(tok)
    except ValueError:
        raise DatasetError(f"{src}: {where}: {what} {tok!r} is not a number") from None


def _parse_timestamp(tok, src, where) -> float:
    """A timestamp token's value: a finite number (``1`` and ``1.0`` are the same time)."""
    v = _parse_float(tok, src, where, "timestamp")
    if not np.isfinite(v):
        raise DatasetError(f"{src}: {where}: timestamp {tok!r} is not a finite number")
    return v


def _load_dsutils(folder: Path, name: str, annotated_only: bool, angle: str) -> Dataset:
    fpath, gpath = folder / "features.txt", folder / "group_names.txt"
    if not fpath.is_file():
        raise DatasetError(f"{fpath}: file not found")
    _need_annotations(gpath, fpath, annotated_only)
    if angle not in ("head", "body"):
        raise ValueError(f"angle must be 'head' or 'body', got {angle!r}")

    rows = []
    with open(fpath, encoding="utf-8-sig", errors="replace") as fh:
        lines = [(n, ln.split()) for n, ln in enumerate(fh, 1) if ln.strip()]
    # Two angles per person (SALSA: head, body) or one (Cocktail Party): decide from the
    # widest line: tokens between consecutive ids.
    n_angles = None
    for n, toks in lines:
        where = f"line {n}"
        ts = toks[0]
        _parse_timestamp(ts, fpath, where)
        body = [t for t in toks[1:] if t != "fake"]
        if not body:        # a timestamp alone (or padding alone): a moment with nobody in view
            rows.append((n, ts, np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0)))
            continue
        starts = [k for k, t in enumerate(body) if t.startswith("ID_")]
        if not starts or starts[0] != 0:
            raise DatasetError(f"{fpath}: {where}: expected 'timestamp ID_xxx x y theta ...'")
        widths = {b - a for a, b in zip(starts, starts[1:] + [len(body)])}
        if len(widths) != 1 or widths.pop() not in (4, 5):
            raise DatasetError(f"{fpath}: {where}: each person needs 'ID x y theta' or 'ID x y head body'")
        w = starts[1] - starts[0] if len(starts) > 1 else len(body)
        if n_angles is None:
            n_angles = w - 3
        elif w - 3 != n_angles:
            raise DatasetError(f"{fpath}: {where}: {w - 3} angles per person, earlier lines have {n_angles}")
        if angle == "body" and n_angles == 1:
            raise DatasetError(f"{fpath}: angle='body' asks for body orientations, but this file has one "
                             "orientation per person ('ID x y theta'); leave angle='head'")
        col = 3 if angle == "head" else 4
        ids, xy, yaw = [], [], []
        for s in starts:
            ids.append(_parse_id(body[s], fpath, where))
            xy.append([_parse_float(body[s + 1], fpath, where, "x"), _parse_float(body[s + 2], fpath, where, "y")])
            yaw.append(_parse_float(body[s + col], fpath, where, "angle"))
        ids, xy, yaw = np.array(ids, dtype=np.int64), np.array(xy, float), np.array(yaw, float)
        _check_frame(fpath, where, ids, xy, yaw)
        rows.append((n, ts, ids, xy, yaw))

    groups_at = {}
    with (open(gpath, encoding="utf-8-sig", errors="replace") if gpath.is_file() else io.StringIO()) as fh:
        for n, ln in enumerate(fh, 1):
            toks = ln.split()
            if not toks:
                continue
            where = f"line {n}"
            ts = toks[0]
            _parse_timestamp(ts, gpath, where)
            key = Decimal(ts)
            groups, cur = [], None
            for t in toks[1:]:
                if t == "<":
                    if cur is not None:
                        raise DatasetError(f"{gpath}: {where}: '<' inside a group")
                    cur = []
                elif t == ">":
                    if cur is None:
                        raise DatasetError(f"{gpath}: {where}: '>' without '<'")
                    if cur:
                        groups.append(tuple(cur))
                    cur = None
                else:
                    if cur is None:
                        raise DatasetError(f"{gpath}: {where}: id {t!r} outside '< ... >'")
                    cur.append(_parse_id(t, gpath, where))
            if cur is not None:
                raise DatasetError(f"{gpath}: {where}: group not closed with '>'")
            if key in groups_at:
                raise DatasetError(f"{gpath}: {where}: timestamp {ts} annotated twice (first on "
                                   f"{groups_at[key][1]})")
            groups_at[key] = (tuple(groups), where, ts)

    # timestamps are matched by their exact value, as prediction files match them: 1 and 1.0
    # are one time (decimals, not floats, so that long integer timestamps stay apart)
    feat_ts = {}
    for n, ts, *_ in rows:
        key = Decimal(ts)
        if key in feat_ts:
            raise DatasetError(f"{fpath}: line {n}: timestamp {ts} appears twice (first on line {feat_ts[key]})")
        feat_ts[key] = n
    for key, (_, where, ts) in groups_at.items():
        if key not in feat_ts:
            raise DatasetError(f"{gpath}: {where}: timestamp {ts} has no line in {fpath.name}")

    frames, notes, units = [], [], _UnitsTally(fpath)
    # one type of timestamp a file: numbers, unless some token a float cannot hold (then every
    # one stays as the file spells it, so that they still sort and compare with each other)
    stamps = [_num(ts) for _, ts, *_ in rows]
    if any(isinstance(v, str) for v in stamps):
        stamps = [ts for _, ts, *_ in rows]
    for (n, ts, ids, xy, yaw), stamp in zip(rows, stamps):
        groups, key = None, Decimal(ts)
        if key in groups_at:
            groups, gwhere, _ = groups_at[key]
            groups = _check_groups(gpath, gwhere, ids, groups, notes)
        elif annotated_only:
            continue
        units.add(f"line {n}", xy, yaw)
        frames.append((key, Frame(timestamp=stamp, ids=ids, xy=xy, yaw=yaw, groups=groups,
                                  check_units=False)))
    _check_some_frames(frames, fpath, gpath, len(rows), annotated_only)
    units.warn()
    frames.sort(key=lambda p: p[0])  # time order (SALSA's file ends with an out-of-order line), exact
    frames = [f for _, f in frames]
    return Dataset(name=name, frames=frames, extent=_extent_from_data(frames), extent_source="data",
                   path=folder, units="m", notes=notes)


def _num(tok: str):
    """A timestamp token as a number when a number holds it exactly (an int, or a float
    that reads back as the same decimal), else the string as the file spells it: two
    timestamps that differ past a float's 17 digits must stay two."""
    try:
        return int(tok)
    except ValueError:
        pass
    v = float(tok)
    return v if Decimal(repr(v)) == Decimal(tok) else tok


# --------------------------------------------------------------------------------------
# resolution


def data_roots() -> list[Path]:
    """Folders searched for named datasets: ``$OSPACE_DATA`` (``os.pathsep``-separated), then the cache."""
    from .fetch import cache_dir

    roots = [Path(p).expanduser() for p in os.environ.get("OSPACE_DATA", "").split(os.pathsep) if p]
    roots.append(cache_dir())
    return roots


def find_dataset(name_or_path) -> Path:
    """The folder of a dataset given its name or a path.

    A path (absolute, or an existing relative folder) is used as it is. A name from
    :data:`KNOWN_DATASETS` (or a layout path such as ``gcff/CocktailParty``) is looked up
    under each of :func:`data_roots`. Raises :class:`DatasetError` when nothing is found.
    """
    s = str(name_or_path)
    p = Path(s).expanduser()
    if p.is_dir() and (s not in KNOWN_DATASETS or p.is_absolute()):
        return p
    if p.is_file() and (s not in KNOWN_DATASETS or p.is_absolute()):
        hint = f"give the folder that holds it, {p.parent}" if _looks_like_dataset(p.parent) else \
            "give the dataset's folder (features.mat or features.txt and its annotations)"
        raise DatasetError(f"{p}: is a file; {hint}")
    if p.is_absolute():
        raise DatasetError(f"{p}: no such dataset folder")
    rel = KNOWN_DATASETS.get(s, s)
    tried = []
    for root in data_roots():
        cand = root / rel
        tried.append(str(cand))
        if _looks_like_dataset(cand):
            if p.is_dir() and _looks_like_dataset(p) and p.resolve() != cand.resolve():
                warnings.warn(f"{s!r} is the known dataset, read from {cand}; the folder ./{s} here is not read "
                              f"(give ./{s} for it)", stacklevel=2)
            return cand
    if s.endswith(("/", "\\")) or s.startswith(("./", "../", "~")):     # meant as a folder, not a name
        raise DatasetError(f"{s}: no such dataset folder (from {Path.cwd()})")
    from .fetch import SOURCES   # the names fetch can download (DANTE's Cocktail Party file too)

    where = "set OSPACE_DATA to the folder that holds gcff/ and dsutils/, or give the dataset's folder"
    if s in SOURCES:
        hint = f"python -m ospace_lib fetch {s} downloads it; or {where}"
    else:
        hint = f"known names: {', '.join(SOURCES)}; or {where}"
    raise DatasetError(f"dataset {s!r} not found (looked in {', '.join(tried) or 'no data roots'}); {hint}")


def _looks_like_dataset(folder: Path) -> bool:
    return (folder / "features.mat").is_file() or (folder / "features.txt").is_file()


def _name_for(folder: Path) -> str:
    parts = folder.resolve().parts
    for name, rel in KNOWN_DATASETS.items():
        if tuple(parts[-len(rel.split("/")):]) == tuple(rel.split("/")):
            return name
    if len(parts) >= 2 and parts[-2] in ("gcff", "dsutils"):
        return parts[-1] if parts[-2] == "gcff" else f"{parts[-2]}/{parts[-1]}"
    return folder.name


def load_dataset(name_or_path, *, annotated_only: bool = True, angle: str = "head") -> Dataset:
    """Load a dataset by name or folder.

    Parameters
    ----------
    name_or_path : str or Path
        ``CocktailParty``, ``CoffeeBreak/Seq1``, ``CoffeeBreak/Seq2``, ``SALSA`` or a folder.
    annotated_only : bool, default True
        Return only frames that have ground-truth groups (none at all is an error).
        ``False``: every frame; the ground-truth file (``groundtruth.mat``,
        ``group_names.txt``) may then be absent, for a recording without annotations.
    angle : {"head", "body"}
        Which orientation to use where a file has two (SALSA); ``"body"`` for a file with
        one orientation per person is a ValueError.
    """
    if angle not in ("head", "body"):
        raise ValueError(f"angle must be 'head' or 'body', got {angle!r}")
    folder = find_dataset(name_or_path)
    name = str(name_or_path) if str(name_or_path) in KNOWN_DATASETS else _name_for(folder)
    if (folder / "features.mat").is_file() or (folder / "groundtruth.mat").is_file():
        if angle == "body":
            raise DatasetError(f"{folder}: angle='body' asks for body orientations, but GCFF's features.mat has "
                             "one orientation per person; leave angle='head'")
        return _load_gcff(folder, name, annotated_only)
    if (folder / "features.txt").is_file() or (folder / "group_names.txt").is_file():
        return _load_dsutils(folder, name, annotated_only, angle)
    raise DatasetError(f"{folder}: neither GCFF files (features.mat) nor DS_utils files (features.txt) found")


# --------------------------------------------------------------------------------------
# sequential splits

#: The paper's split: first 80 % train, next 10 % validation, last 10 % test.
SPLITS = ("train", "val", "test")


def seq_split(n: int, fractions=(0.8, 0.1, 0.1)) -> dict[str, slice]:
    """Sequential train/val/test slices over ``n`` frames in time order (never shuffled).

    >>> seq_split(320)
    {'train': slice(0, 256, None), 'val': slice(256, 288, None), 'test': slice(288, 320, None)}
    """
    if n < 3:
        raise ValueError(f"need at least 3 frames to split, got {n}")
    try:
        fr = [float(x) for x in fractions]
    except (TypeError, ValueError):
        fr = []
    if len(fr) != 3 or not all(0 < x <= 1 for x in fr) or abs(sum(fr) - 1) > 1e-9:
        raise ValueError(f"fractions must be three numbers in (0, 1] for train, val and test that sum to 1, "
                         f"got {fractions!r}")
    a = int(round(fr[0] * n))
    b = int(round((fr[0] + fr[1]) * n))
    if not 0 < a < b < n:
        raise ValueError(f"fractions {fractions!r} of {n} frames leave a part empty: train {a}, val {b - a}, "
                         f"test {n - b} frames")
    return {"train": slice(0, a), "val": slice(a, b), "test": slice(b, n)}


def sequential_folds(n: int, k: int = 5, protocol: str = "ours") -> list[dict[str, slice | list]]:
    """``k`` sequential cross-validation folds over ``n`` frames in time order.

    Fold ``i`` tests on the i-th contiguous block. Two protocols choose its validation
    frames:

    * ``"ours"`` (the ``cv5-fold<k>`` splits): the next block (the previous one for the
      last fold); ``"val"`` is a slice.
    * ``"dante"`` (``cv5-dante-fold<k>``, as DANTE's ``build_dataset.py`` cuts them): as
      many frames as a block holds (its even part, ``v = 2 * (b // 2)`` for a block of
      ``b``), *sandwiching* the test block: the ``v/2`` frames just before it and the
      ``v/2`` just after; the first fold takes all ``v`` after, the last all ``v``
      before. ``"val"`` is a list of slices (two pieces for the middle folds). Cocktail
      Party's 320 frames: test blocks of 64, 64 validation frames, 192 training frames.

    Everything else trains. Returns, per fold, ``{"test": slice, "val": slice or [slice,
    ...], "train": [slice, ...]}``.
    """
    if protocol not in ("ours", "dante"):
        raise ValueError(f"unknown fold protocol {protocol!r}: use 'ours' (validation the next block) "
                         "or 'dante' (validation around the test block)")
    if k < 3 or n < (2 * k if protocol == "dante" else k):
        raise ValueError(f"need k >= 3 and at least {'2k' if protocol == 'dante' else 'k'} frames, got k={k}, n={n}")
    edges = [int(round(i * n / k)) for i in range(k + 1)]
    blocks = [slice(edges[i], edges[i + 1]) for i in range(k)]
    out = []
    for i in range(k):
        if protocol == "ours":
            v = i + 1 if i + 1 < k else i - 1
            train = [blocks[j] for j in range(k) if j not in (i, v)]
            out.append({"test": blocks[i], "val": blocks[v], "train": _merge(train)})
            continue
        s, e = edges[i], edges[i + 1]
        v = 2 * ((e - s) // 2)
        if i == 0:
            val = [slice(e, e + v)]
        elif i == k - 1:
            val = [slice(s - v, s)]
        else:
            val = [slice(s - v // 2, s), slice(e, e + v // 2)]
        lo, hi = min(val[0].start, s), max(val[-1].stop, e)
        train = [sl for sl in (slice(0, lo), slice(hi, n)) if sl.stop > sl.start]
        out.append({"test": slice(s, e), "val": val, "train": train})
    return out


def _merge(slices):
    merged = []
    for s in sorted(slices, key=lambda s: s.start):
        if merged and merged[-1].stop == s.start:
            merged[-1] = slice(merged[-1].start, s.stop)
        else:
            merged.append(s)
    return merged
