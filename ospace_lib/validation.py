"""The one boundary check: every array a user hands the library passes through here.

A frame's positions and orientations (:func:`check_positions`, which also warns about
units, :func:`units_problems`), person ids (:func:`check_ids`), angles wrapped to
(-pi, pi] (:func:`wrap_angle`), and the room geometry's extents, point arrays, positive
numbers and image sizes. Each check returns clean arrays or raises a
:class:`ValueError` that says what was expected and what was given.

Values that are valid numbers but probably in the wrong unit (centimetres for metres,
degrees for radians) are not refused: they raise a :class:`UnitsWarning` that names the
fix.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import re
import sys
import warnings
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numpy as np

__all__ = ["wrap_angle", "check_positions", "check_ids", "units_problems", "UnitsWarning",
           "UNIT_FIXES", "CM_SUSPECT_M", "DEG_SUSPECT_RAD", "DEG_FRACTIONAL_SHARE", "DEG_FRACTIONAL_SUSPECT", "check_extent", "check_points", "check_positive",
           "check_image_size", "check_switch", "check_number", "check_whole", "scalar_timestamp", "timestamp_value", "check_output_path", "output_file", "OutputError", "check_annotated", "ParameterError",
           "check_groups", "person_id", "person_ids"]

#: Positions whose typical nearest-neighbour distance (the median over people of the
#: distance to their nearest neighbour) is above this many metres look like centimetres.
#: People in a room stand about 0.5 to 3 m from their nearest neighbour, so in
#: centimetres 50 or more; in metres, a robot may see a few people far apart (10 or 20 m
#: in a hall), who are in no group and must not be told to divide by 100.
CM_SUSPECT_M = 25.0

#: Orientations look like degrees when one is larger in magnitude than this (radians)
#: and all of them are whole numbers, or, for fractional ones, when nearly all of them
#: are (:data:`DEG_FRACTIONAL_SHARE`) and one is over :data:`DEG_FRACTIONAL_SUSPECT`.
DEG_SUSPECT_RAD = 2 * np.pi + 0.01

#: Fractional orientations look like degrees when at least this share of a frame's are
#: over 2 pi in magnitude: about 96 % of orientations drawn evenly over a turn of 360
#: degrees are. Unwrapped radians a few turns off, as SALSA's raw file holds (up to 65),
#: leave more people within a turn: at most 78 % of a SALSA frame's are over 2 pi.
DEG_FRACTIONAL_SHARE = 0.9

#: ... and one of them is over this: an eighth of a turn in degrees, seven turns in radians.
DEG_FRACTIONAL_SUSPECT = 45.0

#: The problem and its fix, by the key :func:`units_problems` reports it under.
UNIT_FIXES = {
    "centimetres": "positions look like centimetres: divide by 100",
    "degrees": "orientations look like degrees: convert them to radians, e.g. with numpy.radians",
}

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep

# above this many people the nearest neighbours come from a k-d tree, not a P x P matrix
_DENSE_NN_MAX = 512


class UnitsWarning(UserWarning):
    """Positions or orientations that look like the wrong unit (the message names the fix)."""


def wrap_angle(a):
    """Wrap angles (radians) to the interval (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi  # [-pi, pi)
    return np.where(w <= -np.pi, w + 2 * np.pi, w)


#: The largest position (metres) or orientation (radians) a frame may hold: no room is a
#: thousand kilometres wide, and up to this offset the detectors that may move the floor
#: give the same groups as at the origin (``tests/test_contract.py``).
MAX_POSITION = 1e6


def check_positions(xy, yaw, *, where: str | None = None, check_units: bool = True
                    ) -> tuple[np.ndarray, np.ndarray]:
    """One frame's positions and orientations as float arrays.

    Parameters
    ----------
    xy : array_like, shape (P, 2)
        Floor positions in metres. A transposed (2, P) array is refused, not silently
        reshaped.
    yaw : array_like, shape (P,)
        Orientations in radians (any range; they are not wrapped here).
    where : str, optional
        Where the frame comes from (e.g. ``"frame 12.5"``); it starts the warning.
    check_units : bool, default True
        Warn (:class:`UnitsWarning`) when the values look like centimetres or degrees
        (:func:`units_problems`).

    Returns
    -------
    xy : ndarray of float, shape (P, 2)
    yaw : ndarray of float, shape (P,)
        An empty frame may be given as any empty arrays; it comes back as (0, 2) and (0,).

    Raises
    ------
    ValueError
        If a value is not a finite number or lies beyond :data:`MAX_POSITION`, the shapes
        are not (P, 2) and (P,), or the lengths differ.
    """
    for name, a in (("positions", xy), ("orientations", yaw)):
        if a is None:               # a cast would make it one NaN, and the message a shape ()
            raise ValueError(f"{name} missing (None): give positions (P, 2) and orientations (P,)")
        if np.ma.isMaskedArray(a) and np.ma.is_masked(a):
            raise ValueError(f"{name} are a masked array with masked values: drop those people, or fill them")
        try:
            kind = np.asarray(a).dtype.kind
        except (TypeError, ValueError):
            kind = None              # ragged: the cast below says so
        if kind in ("b", "c"):       # a cast would pass True as 1.0 and drop an imaginary part
            got = (f"{a.dtype} array" if isinstance(a, np.ndarray)
                   else f"{type(a).__name__} of {'bools' if kind == 'b' else 'complex numbers'}")
            raise ValueError(f"{name} must be real numbers, got a {got}")
    try:
        xy = np.asarray(xy, dtype=float)
        yaw = np.asarray(yaw, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"positions and orientations must be numbers ({e})") from None
    if xy.size == 0 and yaw.size == 0:
        return np.zeros((0, 2)), np.zeros(0)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"positions must have shape (P, 2), one (x, y) row a person; got {xy.shape}")
    if yaw.ndim != 1:
        raise ValueError(f"orientations must have shape (P,), one angle a person; got {yaw.shape}")
    if len(xy) != len(yaw):
        raise ValueError(f"{len(xy)} positions but {len(yaw)} orientations")
    if not (np.all(np.isfinite(xy)) and np.all(np.isfinite(yaw))):
        raise ValueError("positions and orientations must be finite (no NaN or inf)")
    if np.any(np.abs(xy) > MAX_POSITION) or np.any(np.abs(yaw) > MAX_POSITION):
        raise ValueError(f"positions and orientations must lie within {MAX_POSITION:g} of 0 (metres, radians); "
                         f"got {max(np.abs(xy).max(), np.abs(yaw).max()):.10g}. For map coordinates (UTM, say) "
                         "subtract a local origin near the people first: the detectors read only where people "
                         "stand relative to each other (the paper's model, relative to its room)")
    if check_units:
        for problem in units_problems(xy, yaw).values():
            warnings.warn(f"{where}: {problem}" if where else problem, UnitsWarning,
                          stacklevel=_stacklevel_outside_library())
    return xy, yaw


def frame_positions(frame) -> tuple[np.ndarray, np.ndarray]:
    """A frame's ``(xy, yaw)``, checked as :func:`check_positions` checks them; the units
    of a :class:`~ospace_lib.Frame` are not checked again (they were when it was built, and
    its loader warned once for the whole file), those of anything else with ``xy`` and
    ``yaw`` are."""
    return check_positions(frame.xy, frame.yaw, check_units=not getattr(frame, "units_checked", False))


def _stacklevel_outside_library() -> int:
    """The ``stacklevel`` for a ``warnings.warn`` in the function that calls this one so
    the warning points at the first caller outside ospace_lib (the user's line, not the
    library's). A dataclass's generated ``__init__`` called from library code (``Frame``'s)
    counts as library code."""
    frame, level, inside = sys._getframe(1), 1, True
    while frame is not None:
        code = frame.f_code
        inside = code.co_filename.startswith(_PACKAGE_DIR) or (
            inside and code.co_filename == "<string>" and code.co_name == "__init__")
        if not inside:
            return level
        frame, level = frame.f_back, level + 1
    return max(level - 1, 1)


class ParameterError(ValueError):
    """A ValueError about one parameter of a constructor, whose name it carries in
    :attr:`parameter`, so that a command line can name its own option instead."""

    def __init__(self, message: str, parameter: str | None = None):
        super().__init__(message)
        self.parameter = parameter


def _which(frame, what: str) -> str:
    """``what`` (a message about one frame) led by the frame's timestamp; a frame of a bare
    ``predict(xy, yaw)`` has none, and its caller names it (a tracker, by its timestamp)."""
    ts = getattr(frame, "timestamp", None)
    lead = f"the frame at timestamp {ts!r}: "
    return what if ts is None or what.startswith(lead) else lead + what


@contextlib.contextmanager
def naming_frame(frame):
    """Within it, a ValueError about one frame is raised again (its own type) led by the
    frame's timestamp (:func:`_which`), unless it already names it or the frame has none."""
    try:
        yield
    except ValueError as e:
        msg = _which(frame, str(e))
        if msg == str(e):
            raise
        raise type(e)(msg) from None


def check_annotated(frames, what: str) -> list:
    """``frames`` as a list, each one annotated (its ``groups`` known), else a ValueError
    that names the first frame without and says ``what`` needed them: a frame without
    annotations scored as "no groups" would make a cut that predicts nothing look perfect."""
    frames = list(frames)
    for f in frames:
        if getattr(f, "groups", None) is None:
            raise ValueError(f"frame {getattr(f, 'timestamp', None)!r} has no annotated groups: {what}")
    return frames


def scalar_timestamp(ts):
    """A 0-d array's scalar (what ``np.asarray(t)`` makes of a timestamp ``t``); anything
    else as it is."""
    return ts[()] if isinstance(ts, np.ndarray) and ts.ndim == 0 else ts


def timestamp_value(ts) -> Decimal | None:
    """A timestamp's value as an exact decimal: of a real number (``1 == 1.0``; a
    ``Decimal``, a 0-d array; a ``Fraction`` whose decimal does not end is rounded to 28
    significant digits), or of a
    string that spells one (``"12.5"``, as data files write them); NaN and infinities
    included (the caller decides what they mean). None for anything else (None, a label
    like ``"empty"``, a bool, a date or a time span)."""
    ts = scalar_timestamp(ts)
    if isinstance(ts, (bool, np.bool_, np.timedelta64)):   # numpy counts a timedelta64 as a real number
        return None
    if isinstance(ts, Decimal):
        return ts
    if isinstance(ts, numbers.Rational) and not isinstance(ts, numbers.Integral):   # a Fraction
        return Decimal(ts.numerator) / Decimal(ts.denominator)
    if isinstance(ts, numbers.Real):
        try:
            return Decimal(str(ts))
        except InvalidOperation:                    # a real number whose str() is no decimal
            return Decimal(float(ts))
    if isinstance(ts, str):
        try:
            return Decimal(ts.strip())
        except InvalidOperation:
            return None
    return None


class OutputError(OSError):
    """An output file cannot be written where it was asked for (the message names it)."""


def check_output_path(path, inputs=()) -> Path:
    """An output file's ``path``, its folder made and checked writable, before a long run
    writes it (so that a run is not lost at its end); a ValueError says why it cannot be.
    ``inputs`` are what the run reads (those that are not files, say a pretrained name, are
    passed over): the output may not be one of them (a recording overwritten by its own
    predictions is lost)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a folder; give a file name for the output")
    for src in map(Path, inputs):
        if src.is_file() and path.exists() and os.path.samefile(path, src):
            raise ValueError(f"{path}: is a file this command reads ({src}); give another file for the output")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{path}: cannot make its folder ({e.strerror or e})") from None
    probe = path.parent / f".{path.name}.write-test"
    try:
        probe.write_bytes(b"")
    except OSError as e:
        raise ValueError(f"{path}: cannot write there ({e.strerror or e})") from None
    probe.unlink()
    return path


@contextlib.contextmanager
def output_file(path):
    """Open ``path`` to write text, all or nothing: a regular file (or a new one) is
    written beside it under a temporary name and takes its place only when the block ends
    without an error, so a run that fails leaves the earlier file as it was. A link
    (``/dev/stdout``) and anything not a regular file (a pipe, a device) is written
    through as it is, never replaced. An error in writing is an :class:`OutputError` that
    names the file."""
    path = Path(path)
    direct = path.is_symlink() or (path.exists() and not path.is_file())
    tmp = path if direct else path.with_name(f".{path.name}.partial")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            yield fh
        if not direct:
            os.replace(tmp, path)
    except OSError as e:
        if not direct:
            tmp.unlink(missing_ok=True)
        raise OutputError(f"{path}: cannot write it ({e.strerror or e})") from None
    except BaseException:
        if not direct:
            tmp.unlink(missing_ok=True)
        raise


def _median_nearest_neighbour(xy: np.ndarray) -> float:
    """The median over people of the distance to their nearest neighbour (NaN below 2 people)."""
    P = len(xy)
    if P < 2:
        return float("nan")
    if P <= _DENSE_NN_MAX:
        d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
        np.fill_diagonal(d, np.inf)
        nn = d.min(axis=1)
    else:
        from scipy.spatial import cKDTree

        nn = cKDTree(xy).query(xy, k=2)[0][:, 1]
    return float(np.median(nn))


def units_problems(xy, yaw) -> dict[str, str]:
    """Why one frame's (already checked) positions and orientations look like the wrong unit.

    Two heuristics, each cheap and silent on every frame of the four published datasets:

    * centimetres: the median over people of the distance to their nearest neighbour is
      over :data:`CM_SUSPECT_M` (25 m). Needs two people or more.
    * degrees: some ``|yaw|`` is over :data:`DEG_SUSPECT_RAD` (2 pi + 0.01) and every
      orientation is a whole number, or 90 % of them are over it and one is over
      :data:`DEG_FRACTIONAL_SUSPECT` (45): fractional degrees. Unwrapped radians a few
      turns off leave more people within a turn.

    Parameters
    ----------
    xy : ndarray of float, shape (P, 2)
    yaw : ndarray of float, shape (P,)

    Returns
    -------
    dict of str to str
        ``"centimetres"`` and/or ``"degrees"`` to a sentence that starts with the fix
        (:data:`UNIT_FIXES`) and then says what was measured; empty when nothing looks wrong.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    out = {}
    nn = _median_nearest_neighbour(xy)
    if nn > CM_SUSPECT_M:
        out["centimetres"] = (f"{UNIT_FIXES['centimetres']} (expected metres; the median distance from a "
                              f"person to their nearest neighbour is {nn:.4g}, over {CM_SUSPECT_M:g} m)")
    over = np.abs(yaw) > DEG_SUSPECT_RAD
    if yaw.size and over.any():
        if np.all(yaw == np.round(yaw)):
            out["degrees"] = (f"{UNIT_FIXES['degrees']} (expected radians; every orientation is a whole "
                              f"number and the largest |yaw| is {np.max(np.abs(yaw)):g}, over 2 pi)")
        elif over.mean() >= DEG_FRACTIONAL_SHARE and np.max(np.abs(yaw)) > DEG_FRACTIONAL_SUSPECT:
            out["degrees"] = (f"{UNIT_FIXES['degrees']} (expected radians; {int(over.sum())} of {yaw.size} "
                              f"orientations are over 2 pi in magnitude, the largest {np.max(np.abs(yaw)):g})")
    return out


def check_ids(ids, n: int | None = None) -> np.ndarray:
    """Person ids as a 1-D int64 array: whole numbers, each person their own.

    Parameters
    ----------
    ids : array_like, shape (P,)
        Integers, floats that are whole numbers (``3.0``, as MATLAB files give them) or
        strings of integers (``"7"``).
    n : int, optional
        The number of people the ids are for (the frame's positions); checked when given.

    Returns
    -------
    ndarray of int64, shape (P,)

    Raises
    ------
    ValueError
        If an id is fractional, NaN or infinite, a boolean, a string that is not an
        integer or too large for int64 (the message lists those values), if ids repeat (it
        lists the repeated ids), if ``ids`` is not 1-D, or if there are not ``n`` of them.
    """
    a = np.asarray(ids)
    if a.size == 0:
        a = a.reshape(0)
    if a.ndim != 1:
        raise ValueError(f"person ids must have shape (P,), one id a person; got {a.shape}")
    if a.dtype.kind == "b":
        raise ValueError(f"person ids must be integers, got booleans {a.tolist()}")
    if a.dtype.kind in "iu":
        if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
            raise ValueError(f"person ids must fit in int64, got {a[a > np.iinfo(np.int64).max].tolist()}")
        out = a.astype(np.int64)
    elif a.dtype.kind == "f":
        bad = ~np.isfinite(a) | (a != np.round(a)) | (np.abs(a) >= 2.0**63)
        if np.any(bad):
            raise ValueError(f"person ids must be integers (whole numbers), got {a[bad].tolist()}")
        out = a.astype(np.int64)
    else:  # strings, objects, mixtures
        vals, bad = [], []
        for v in a.tolist():
            try:
                if isinstance(v, (bool, np.bool_)):
                    raise TypeError
                if isinstance(v, (str, bytes)):
                    iv = int(v.strip())
                else:
                    fv = float(v)
                    iv = int(fv)
                    if iv != fv:
                        raise ValueError
                if not -(2**63) <= iv < 2**63:
                    raise ValueError
            except (TypeError, ValueError, OverflowError):
                bad.append(v)
                continue
            vals.append(iv)
        if bad:
            raise ValueError(f"person ids must be integers, got {bad}")
        out = np.array(vals, dtype=np.int64)
    srt = np.sort(out)
    repeated = srt[1:][srt[1:] == srt[:-1]]
    if repeated.size:
        raise ValueError(f"duplicate person ids {np.unique(repeated).tolist()}: each person needs their own id")
    if n is not None and len(out) != n:
        raise ValueError(f"{len(out)} ids for {n} people")
    return out


_INTS = frozenset({int})
_WHOLE = re.compile(r"\s*[+-]?[0-9]+\s*")


def person_id(m) -> int:
    """One person id as an int: a whole number (``3``, ``3.0`` or ``"3"``, as ids may be
    spelled), never 1.5 or True. :func:`check_ids` does the same for a frame's array of
    ids; this is the quick one for a group's members."""
    if type(m) is int:
        return m
    if isinstance(m, np.integer):
        return int(m)
    if isinstance(m, str):
        if _WHOLE.fullmatch(m):
            return int(m)
    elif not isinstance(m, (bool, np.bool_)) and isinstance(m, numbers.Real) and np.isfinite(m) and m == int(m):
        return int(m)
    raise ValueError(f"person ids must be whole numbers, got {m!r}")


def person_ids(group) -> tuple:
    """A group's members as ints (:func:`person_id`); a group of ints, the common case,
    passes without a call a member."""
    g = tuple(group)
    return g if _INTS.issuperset(map(type, g)) else tuple(person_id(m) for m in g)


def check_groups(groups) -> tuple:
    """A frame's true groups as a tuple of tuples of int, singletons included.

    Each group is distinct whole-number ids (:func:`person_id`), and no one is in two
    groups; an empty group holds nobody and is left out. A member need not be among the
    frame's people: the published files annotate a few people the tracker lost, and the
    metric counts them as missed.
    """
    if isinstance(groups, (str, bytes)) or not hasattr(groups, "__iter__"):
        raise ValueError(f"groups must be a sequence of groups of person ids, got {groups!r}")
    out, seen = [], {}
    for g in groups:
        if isinstance(g, (str, bytes)) or not hasattr(g, "__iter__"):
            raise ValueError(f"each group must be a sequence of person ids, got {g!r}")
        g = list(g)
        try:
            members = person_ids(g)
        except ValueError as e:
            raise ValueError(f"group {g!r}: {e}") from None
        if len(set(members)) != len(members):
            raise ValueError(f"group {g!r} lists a person twice")
        if not members:       # an empty row of a .mat file's groups: nobody, so nothing to keep
            continue
        for m in members:
            if m in seen:
                raise ValueError(f"person {m} is in two groups, {seen[m]} and {members}")
            seen[m] = members
        out.append(members)
    return tuple(out)


def check_extent(extent) -> tuple:
    """``(xmin, ymin, xmax, ymax)`` as four floats, with ``xmax > xmin`` and ``ymax > ymin``."""
    try:
        e = np.asarray(extent, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be (xmin, ymin, xmax, ymax) numbers, got {extent!r}") from None
    if e.size != 4 or not np.all(np.isfinite(e)):
        raise ValueError(f"extent must be 4 finite numbers (xmin, ymin, xmax, ymax), got {extent!r}")
    if not (e[2] > e[0] and e[3] > e[1]):
        raise ValueError(f"extent must have xmax > xmin and ymax > ymin, got {tuple(e.tolist())}")
    return tuple(float(v) for v in e)


def check_points(a, name, dim=2) -> np.ndarray:
    """A finite float array ``(N, dim)`` (one point may be given flat); ``name`` goes in the message."""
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


def check_positive(v, name) -> float:
    """A positive finite float."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return f


def check_switch(v, name) -> bool:
    """A constructor's on/off parameter: True or False (a numpy bool, 0 or 1 too), never a
    string such as ``"false"``, which ``bool()`` would turn on."""
    if isinstance(v, (bool, np.bool_)) or (isinstance(v, numbers.Integral) and v in (0, 1)):
        return bool(v)
    raise ParameterError(f"{name} must be True or False, got {v!r}", name)


def check_number(v, name) -> float:
    """A constructor's real-valued parameter as a float (its range is the caller's to
    check), or a ParameterError that names it; a bool or a string is not a number."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        raise ParameterError(f"{name} must be a number, got {v!r}", name)
    return float(v)


def check_whole(v, name, lo=None, hi=None) -> int:
    """A constructor's whole-number parameter as an int, within ``[lo, hi]`` where given
    (an int, or a float like 3.0; not a bool, a fraction or a string), or a ParameterError
    that names it."""
    # an int is whole as it is (a float could not even hold 10**400); a float must be whole
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) or (
            not isinstance(v, numbers.Integral) and not (math.isfinite(v) and float(v).is_integer())):
        raise ParameterError(f"{name} must be a whole number, got {v!r}", name)
    i = int(v)
    if (lo is not None and i < lo) or (hi is not None and i > hi):
        span = f"from {lo} to {hi}" if lo is not None and hi is not None else \
            (f"at least {lo}" if lo is not None else f"at most {hi}")
        raise ParameterError(f"{name} must be a whole number {span}, got {v!r}", name)
    return i


def check_image_size(size) -> tuple:
    """``(width, height)``: two positive whole numbers of pixels."""
    try:
        w, h = (int(s) for s in size)
        ok = all(float(s) == int(s) for s in size)
    except (TypeError, ValueError):
        raise ValueError(f"image_size must be (width, height) in pixels, got {size!r}") from None
    if not ok or w < 1 or h < 1:
        raise ValueError(f"image_size must be two positive integers (width, height), got {size!r}")
    return (w, h)
