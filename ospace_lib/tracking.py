"""Groups over time, for a robot: ids that persist while a group does, and what changed.

:class:`GroupTracker` wraps any :class:`~ospace_lib.detection.Detector`. Frames go in
in time order (:meth:`GroupTracker.update`, one at a time, or :meth:`GroupTracker.run`);
for each it gives the groups with an id each and the events of that frame:

* ``formed``: a group with no predecessor (its id is new);
* ``joined`` / ``left``: a person entered or quit a group that keeps its id;
* ``dissolved``: a group of the previous frame with no successor.

The detector sees each frame's people sorted by their ids, so the groups do not depend
on the order in which perception lists them (GCFF's graph cut, and the pair detector that
reads it, can answer otherwise for the same people in another order).

**Ids.** Each group of the frame is matched to a group of the previous frame by its
members (people are known by their tracker ids): the pairs with the highest Jaccard
overlap first, each group matched at most once, an overlap of at least
``min_overlap`` (default 1/2) needed. So one person joining a pair (2/3) or leaving a
trio (2/3) keeps the id; a pair that loses a member is no group any more.

**Smoothing** (``smooth=n``, causal): a pair of people changes state (together or
apart) only when the detector has said the new state on at least ``k`` of the last
``n`` frames in which both were there (``k``: a majority of ``n`` unless given), a
hysteresis on the detector's co-membership; the groups are the connected components of
the pairs together. A one-frame flicker of the detector then splits no group and
merges none, and nor does a person missing from a few frames (a tracker's dropout): the
pair's votes and state wait for both, and are forgotten once the two have not both been
there for ``n`` frames in a row. Only frames up to ``t`` are used for frame ``t``; ``smooth=0`` (default)
takes each frame's groups as detected.

**Hysteresis** (``margin=x``, causal; detectors with pair probabilities, such as the pair
detector): the detector's probabilities are adjusted before its own clustering runs on
them. A pair linked on the frame before (probability above the cut) stays linked while
its probability stays above ``cut - x``; a pair not linked stays apart while it stays
below ``cut + x``; a pair that was not in the frame before is taken as it is. A change
the detector is sure of passes at once, and only one inside the margin waits until the
probability leaves it: a pair wavering at the cut stops flickering, and no sure change
lags. ``margin=0`` (default): the probabilities as they are.

**Averaging** (``average=n``, causal): before the detector sees a frame, each person's
position and orientation are replaced by their mean (orientation: the circular mean) over
the last ``n`` frames that held them, this one included (:class:`InputAverage`). It
changes the detector's input, not its decisions: where the tracker's error changes from
frame to frame faster than people move, the average holds less of it. Someone not seen
for ``n`` frames starts afresh. ``average=0`` or ``1`` (default 0): each frame as it is.

**Calibration** (``calibrate=True``, causal; the pair detector): in a room the detector
was not trained on, the cut where its probabilities are split into groups is re-chosen on
every frame by the label-free rule of ``det.calibrate``, from the frames seen so far
(:class:`~ospace_lib.beyond.adapt.OnlineCalibration`; no labels read). Left out of
training, that gave each room 0.822 / 0.576 against 0.805 / 0.549 for the trained cut (mean
F1 T=2/3 / T=1 over four datasets). In the room the detector was trained on, leave it off:
there the label-free cut is no better than the trained one on validation frames, and
under DANTE's folds worse (``benchmarks/fold_bounds.py``, its fifth rule).

**Memory** (``memory=m``, causal): a group that goes missing keeps its id for ``m``
frames. If a group with the same members (Jaccard overlap at least ``min_overlap``)
comes back within them, it takes the old id back (with ``joined``/``left`` for the
members that changed) instead of being ``formed`` anew; ``dissolved`` is announced when
it has been missing for more than ``m`` frames (on the ``m + 1``-th frame without it). The groups of each frame stay the detector's
(memory changes ids and events, never who is in which group), so F1 on any frame is the
per-frame detector's.

**Gaps** (``max_gap=g``): memory, smoothing, the hysteresis and the average all count
frames, not time. A frame that comes more than ``g`` after the last frame tracked whose
timestamp can be ordered (frames without one are not looked at; in the
timestamps' own unit for numbers, in seconds for dates, times and time spans) starts them
afresh: every group of before is ``dissolved`` on that frame, and nothing seen before
the gap (votes, probabilities, positions) is read after it. Group ids go on counting, so
an id is never given twice; the label-free cut (``calibrate``) keeps what it learned of
the room. ``max_gap=None`` (default): gaps are not looked at.

**Duplicate tracks** (``merge_within=d``): tracks closer than ``d`` metres facing within
30 degrees of each other are one person tracked twice (:mod:`ospace_lib.duplicates`). The
detector sees that person once, under their lowest id; the other ids get the same group
(or none, for someone alone), so a duplicate of someone alone makes no group of two.
``merge_within=None`` (default): every track is a person. It acts in :meth:`GroupTracker.update`,
which has the positions; ``observe`` and ``observe_affinity`` take the groups or the pair
probabilities they are given as they are.

The command line: ``python -m ospace_lib track --data CocktailParty --out track.jsonl
[--average N] [--calibrate] [--smooth N] [--margin X] [--memory M] [--max-gap G] [--merge-within D]
[--annotated-only]`` writes one JSON line per frame,
``{"timestamp": ..., "groups": [{"id": 3, "members": [ids...]}, ...], "events": [...]}``.
"""

from __future__ import annotations

import copy
import datetime as _dt
import json
import numbers
import sys
import warnings
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .detection import Detector, as_frames, t_key
from .duplicates import _duplicate_of, check_merge
from .neighbourhoods import components, triu_pairs
from .groups import repeated_members
from .validation import (ParameterError, UnitsWarning, _stacklevel_outside_library, check_ids, check_output_path, output_file,
                         check_positions, person_ids, scalar_timestamp, timestamp_value, units_problems)

__all__ = ["GroupTracker", "InputAverage", "TrackedGroup", "TrackedFrame", "id_switches", "track_records"]


@dataclass(frozen=True)
class TrackedGroup:
    """A group of one frame: its persistent ``id`` and its members' ids, ascending."""

    id: int
    members: tuple


@dataclass(frozen=True)
class TrackedFrame:
    """One frame's tracked groups and events (each event a dict: ``type``, ``group``, and
    ``person`` for ``joined``/``left``, ``members`` for ``formed``/``dissolved``)."""

    timestamp: object
    groups: list
    events: list = field(default_factory=list)

    def record(self) -> dict:
        """The JSON line's content."""
        return {"timestamp": self.timestamp,
                "groups": [{"id": g.id, "members": list(g.members)} for g in self.groups],
                "events": copy.deepcopy(self.events)}

    @property
    def member_groups(self) -> list:
        """The groups as tuples of ids, as the metric takes them."""
        return [g.members for g in self.groups]


class InputAverage:
    """Each person's position and orientation averaged over the last ``window`` frames.

    Causal: :meth:`update` takes the frames in time order and answers each from it and
    the frames before it only. A person's position is the mean of their positions in
    the frames of the window that held them; their orientation the circular mean (the
    direction of the summed unit vectors; where those cancel exactly, the latest
    orientation). A person missing from the whole window starts afresh.

    Parameters
    ----------
    window : int
        Frames averaged, this one included (>= 1; 1: the input as it is).

    Examples
    --------
    >>> avg = InputAverage(2)
    >>> xy, yaw = avg.update([7], [[0.0, 0.0]], [0.1])
    >>> xy, yaw = avg.update([7], [[1.0, 0.0]], [0.3])
    >>> xy.tolist(), round(float(yaw[0]), 3)
    ([[0.5, 0.0]], 0.2)
    """

    def __init__(self, window: int):
        if isinstance(window, bool) or not isinstance(window, numbers.Integral) or window < 1:
            raise ValueError(f"window must be an integer >= 1, got {window!r}")
        self.window = int(window)
        self.reset()

    def reset(self) -> None:
        """Forget every frame seen."""
        self._t = 0
        self._seen = {}   # id -> deque of (frame number, x, y, cos yaw, sin yaw)
        self._undo = None

    def update(self, ids, xy, yaw, where: str | None = None, check_units: bool = True
               ) -> tuple[np.ndarray, np.ndarray]:
        """The averaged ``(xy, yaw)`` of this frame's people, rows in the order of ``ids``
        (``check_units=False``: the caller has checked the raw input's units).

        Raises
        ------
        ValueError
            Naming ``where`` (e.g. ``"frame 12"``), when the ids are not distinct integers
            or the positions and orientations are not finite arrays of shapes (P, 2), (P,).
        """
        try:
            # the raw input's units: the mean of orientations in degrees is in radians
            xy, yaw = check_positions(xy, yaw, where=where, check_units=check_units)
            ids = check_ids(ids, len(xy))
        except ValueError as e:
            raise ValueError(f"{where or 'frame'}: {e}") from None
        t, self._t = self._t, self._t + 1
        oldest = t - self.window + 1
        out_xy, out_yaw = np.empty_like(xy), np.empty_like(yaw)
        pids, new, dropped = ids.tolist(), [], {}     # what undo() needs to put this frame back
        for row, pid in enumerate(pids):
            if pid not in self._seen:
                new.append(pid)
            hist = self._seen.setdefault(pid, deque())
            hist.append((t, xy[row, 0], xy[row, 1], np.cos(yaw[row]), np.sin(yaw[row])))
            while hist[0][0] < oldest:
                dropped.setdefault(pid, []).append(hist.popleft())
            h = np.array(hist)[:, 1:]
            m = h.mean(axis=0)
            out_xy[row] = m[:2]
            out_yaw[row] = np.arctan2(m[3], m[2]) if np.hypot(m[2], m[3]) > 1e-12 else yaw[row]
        # people gone for the whole window hold nothing any more
        gone = {p: hist for p, hist in self._seen.items() if hist[-1][0] < oldest}
        for pid in gone:
            del self._seen[pid]
        self._undo = (t, pids, new, dropped, gone)
        return out_xy, out_yaw

    def undo(self) -> None:
        """Take the last :meth:`update` back, as if its frame had never come (a tracker
        does so for a frame its detector refuses). Only the last one, once."""
        if self._undo is None:
            raise ValueError("no update to take back")
        t, ids, new, dropped, gone = self._undo
        self._seen.update(gone)
        for pid in ids:
            hist = self._seen[pid]
            hist.pop()
            hist.extendleft(reversed(dropped.get(pid, ())))
        for pid in new:
            del self._seen[pid]
        self._t, self._undo = t, None


def _whole(x) -> bool:
    """A whole number (an int, or a float like 3.0), not a bool or a fraction like 2.5."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and float(x).is_integer()



def _time_key(timestamp):
    """``(kind, value)`` by which a tracker orders frames, or None for a timestamp that
    cannot be ordered (None, a label); a ValueError naming the frame for a bool, a NaN or
    an infinite number, or a not-a-time."""
    timestamp = scalar_timestamp(timestamp)
    if isinstance(timestamp, (bool, np.bool_)):
        raise ValueError(f"frame {timestamp!r}: a bool is not a timestamp")
    if isinstance(timestamp, (np.ndarray, list, tuple, dict, set, frozenset)):
        # a label must be one value too: an array or a list here is a mistake, not a name
        raise ValueError(f"frame {timestamp!r}: a timestamp is one value (a number, a string, a date or time, "
                         f"or None), not a {type(timestamp).__name__}")
    t = timestamp_value(timestamp)
    if t is not None:
        if not t.is_finite():
            raise ValueError(f"frame {timestamp!r}: the timestamp is not a finite number")
        return "a number", t
    if isinstance(timestamp, (np.datetime64, np.timedelta64)):
        if np.isnat(timestamp):
            raise ValueError(f"frame {timestamp!r}: the timestamp is not a time (NaT)")
        return ("a date and time" if isinstance(timestamp, np.datetime64) else "a time span"), timestamp
    if isinstance(timestamp, _dt.datetime):
        # with a time zone it is compared as it is (after one without, a clear error)
        return "a date and time", timestamp if timestamp.tzinfo is not None else np.datetime64(timestamp, "us")
    if isinstance(timestamp, _dt.date):
        return "a date and time", np.datetime64(timestamp, "D")
    if isinstance(timestamp, _dt.timedelta):
        return "a time span", np.timedelta64(timestamp)
    if isinstance(timestamp, _dt.time):
        return "a time of day", timestamp
    return None


def _dissolved(gid: int, members) -> dict:
    """The event of group ``gid`` dissolved (its last ``members``)."""
    return {"type": "dissolved", "group": gid, "members": sorted(members)}


def _elapsed(kind: str, t, last) -> float:
    """How long after ``last`` ``t`` comes (two values of :func:`_time_key` of one
    ``kind``): in their own unit for numbers, in seconds for the rest."""
    if kind == "a number":
        return float(t - last)
    if kind == "a time of day":       # a time zone's offset counts, as in their order
        def seconds(x):
            off = x.utcoffset()
            return x.hour * 3600 + x.minute * 60 + x.second + x.microsecond / 1e6 - \
                (off.total_seconds() if off is not None else 0.0)
        return seconds(t) - seconds(last)
    if isinstance(t, np.datetime64):   # months and years as calendar dates
        t, last = t.astype("datetime64[us]"), last.astype("datetime64[us]")
    d = t - last
    return float(d / np.timedelta64(1, "s")) if isinstance(d, np.timedelta64) else d.total_seconds()


class GroupTracker:
    """Conversational groups tracked over frames (see the module docstring).

    Parameters
    ----------
    detector : Detector
        Any detector of the contract (``predict(xy, yaw, T=...)``).
    smooth : int, default 0
        The window ``n`` of the causal smoothing, in frames; 0 or 1: none.
    k : int, optional
        Frames of the window that must say a pair's new state; default a majority,
        ``n // 2 + 1``.
    min_overlap : float, default 0.5
        Smallest Jaccard overlap of members for a group to keep a previous group's id.
    memory : int, default 0
        Frames a missing group keeps its id (and its ``dissolved`` event waits); 0: a
        group missing for one frame is dissolved.
    T : {"2/3", "1"}, optional
        Passed to the detector.
    margin : float, default 0
        The hysteresis on pair probabilities, in probability (0 <= margin < 1); needs a
        detector with ``cut(T)`` and ``groups_from_affinity(affinity, T)`` and an
        ``extras["affinity"]`` in its detections (the pair detector has them).
    average : int, default 0
        The window of :class:`InputAverage` over the detector's input, in frames; 0 or
        1: none.
    calibrate : bool, default False
        Re-choose the detector's cut on every frame from the frames seen so far, without
        labels (:class:`~ospace_lib.beyond.adapt.OnlineCalibration`); needs a detector with
        ``calibrate`` (the pair detector). Not with ``margin``.
    max_gap : float, optional
        A frame more than this after the last timestamped one tracked starts afresh (see the module
        docstring); in the timestamps' unit for numbers, in seconds for dates and times.
        Frames whose timestamps cannot be ordered never do.
    merge_within : float, optional
        Tracks closer than this (metres) and facing within 30 degrees of each other are one
        person tracked twice: the detector sees them once (see the module docstring). Say
        0.1; None (default): every track is a person.
    """

    def __init__(self, detector: Detector, smooth: int = 0, k: int | None = None, min_overlap: float = 0.5,
                 T=None, memory: int = 0, margin: float = 0.0, average: int = 0, calibrate: bool = False,
                 max_gap: float | None = None, merge_within: float | None = None):
        if not hasattr(detector, "predict"):
            raise ParameterError(f"detector must be a Detector, got {type(detector).__name__}", "detector")
        self.detector = detector
        if not _whole(smooth) or smooth < 0:
            raise ParameterError(f"smooth must be an integer >= 0, got {smooth!r}", "smooth")
        self.smooth = int(smooth)
        if k is not None and not _whole(k):
            raise ParameterError(f"k must be an integer, got {k!r}", "k")
        self.k = (self.smooth // 2 + 1) if k is None else int(k)
        if self.smooth > 1 and not 1 <= self.k <= self.smooth:
            raise ParameterError(f"k must be between 1 and smooth={self.smooth}, got {k!r}", "k")
        if isinstance(min_overlap, bool) or not isinstance(min_overlap, numbers.Real) or not 0 < min_overlap <= 1:
            raise ParameterError(f"min_overlap must be a number in (0, 1], got {min_overlap!r}", "min_overlap")
        self.min_overlap = float(min_overlap)
        if not _whole(memory) or memory < 0:
            raise ParameterError(f"memory must be an integer >= 0, got {memory!r}", "memory")
        self.memory = int(memory)
        if isinstance(margin, bool) or not (isinstance(margin, numbers.Real) and 0 <= margin < 1):
            raise ParameterError(f"margin must be a number in [0, 1), got {margin!r}", "margin")
        self.margin = float(margin)
        if self.margin and not (hasattr(detector, "groups_from_affinity") and hasattr(detector, "cut")):
            raise ParameterError(f"margin needs a detector with pair probabilities (cut and groups_from_affinity, "
                                 f"as the pair detector has); {type(detector).__name__} has none", "margin")
        if not _whole(average) or average < 0:
            raise ParameterError(f"average must be an integer >= 0, got {average!r}", "average")
        self.average = int(average)
        if not isinstance(calibrate, bool):
            raise ParameterError(f"calibrate must be True or False, got {calibrate!r}", "calibrate")
        if calibrate and not hasattr(detector, "calibrate"):
            raise ParameterError(f"calibrate needs a detector with a cut to calibrate (the pair detector); "
                                 f"{type(detector).__name__} has none", "calibrate")
        if calibrate and self.margin:
            raise ParameterError("calibrate and margin together are not supported: the margin holds pairs at a "
                                 "fixed cut", "calibrate")
        self.calibrate = calibrate
        if max_gap is not None and (isinstance(max_gap, bool) or not isinstance(max_gap, numbers.Real)
                                    or not 0 < max_gap < np.inf):
            raise ParameterError(f"max_gap must be None or a positive finite number, got {max_gap!r}", "max_gap")
        self.max_gap = None if max_gap is None else float(max_gap)
        self.merge_within = None if merge_within is None else check_merge(merge_within, name="merge_within")[0]
        if T is not None:
            try:
                T = t_key(T)
            except ValueError:
                raise ParameterError(f"T must be None, '2/3' or '1', got {T!r}", "T") from None
        self.T = T
        self.reset()

    def reset(self) -> None:
        """Forget every frame seen (ids start again from 0)."""
        self._prev = []          # [(id, frozenset members)]
        self._missing = []       # [(id, frozenset members, frames missing)], memory > 0
        self._next_id = 0
        self._votes = {}         # (a, b) -> deque of 0/1, the detector's word on the pair
        self._state = set()      # pairs (a, b), a < b, together after smoothing
        self._away = {}          # pairs with votes, not both present: frames since they were
        self._linked = np.zeros(0, dtype=np.int64)  # margin: pair keys linked on the frame before
        self._seen = np.zeros(0, dtype=np.int64)    # margin: pair keys present on the frame before
        self._code = {}          # margin: tracker id -> a small number of its own, for the pair keys
        self._last = None        # the last timestamp tracked that can be ordered (see _admit)
        self._pending = []       # events of a gap (max_gap), given with the frame after it
        self._gap = False        # max_gap: whether the frame being admitted comes after a gap
        self._units_warned = False
        self._average = InputAverage(self.average) if self.average > 1 else None
        if self.calibrate:
            from .beyond.adapt import OnlineCalibration

            self._online = OnlineCalibration(self.detector, T=self.T)
        else:
            self._online = None

    # ------------------------------------------------------------------ one frame
    def _admit(self, timestamp, ids, n: int | None = None) -> list:
        """A frame's ids as ints, refused (a ValueError naming the frame) unless they are
        distinct whole numbers (``n`` of them, one a person, when ``n`` is given) and a
        timestamp that can be ordered is later than the last one tracked: a tracker takes
        each moment once, in time order (:meth:`reset` to start again). Timestamps that can
        be ordered are finite numbers (or strings that spell one, as files do), dates and
        times (``datetime``, ``numpy.datetime64``; one with a time zone is not ordered
        against one without), times of day (``datetime.time``) and time spans
        (``timedelta``, ``numpy.timedelta64``); every frame's must then be of the same kind. Frames with
        anything else (None, a label) cannot be ordered and are taken in the order given."""
        key = _time_key(timestamp)
        if key is not None and self._last is not None:
            (kind, t), (last_kind, last) = key, _time_key(self._last)
            if kind != last_kind:
                raise ValueError(f"frame {timestamp!r}: its timestamp is {kind}, the last frame tracked's "
                                 f"({self._last!r}) {last_kind}: give every frame the same kind of timestamp "
                                 "(reset() to start again)")
            try:
                later = t > last
            except TypeError as e:      # a datetime with a time zone after one without
                raise ValueError(f"frame {timestamp!r}: cannot be ordered after the last frame tracked "
                                 f"({self._last!r}): {e}") from None
            if not later:
                raise ValueError(f"frame {timestamp!r}: not after the last frame tracked ({self._last!r}); "
                                 "frames come in time order, each once (reset() to start again)")
        try:
            ids = [int(i) for i in check_ids(ids, n)]
        except ValueError as e:
            raise ValueError(f"frame {timestamp!r}: {e}") from None
        # a gap (max_gap) is acted on once the frame is accepted (_after_gap): a refused
        # frame leaves the tracker as it was
        self._gap = False
        if self.max_gap is not None and key is not None and self._last is not None:
            try:
                self._gap = _elapsed(kind, t, last) > self.max_gap
            except TypeError:      # numpy's months and years have no length in seconds
                raise ValueError(f"frame {timestamp!r}: max_gap needs timestamps whose differences have a length "
                                 "in seconds (not a numpy time span in months or years)") from None
        return ids

    def _after_gap(self) -> None:
        """Forget every frame before a gap (``max_gap``), if :meth:`_admit` saw one for
        the frame being tracked: the groups of before dissolve (their events go with this
        frame), ids go on counting."""
        if not self._gap:
            return
        self._gap = False
        self._pending += [_dissolved(gid, pm) for gid, pm in self._prev] + \
                         [_dissolved(gid, pm) for gid, pm, _ in self._missing]
        self._prev, self._missing = [], []
        self._votes, self._state, self._away = {}, set(), {}
        self._linked = self._seen = np.zeros(0, dtype=np.int64)
        if self._average is not None:
            self._average.reset()

    def update(self, frame) -> TrackedFrame:
        """Track one frame (anything with ``ids``, ``xy``, ``yaw``; ``timestamp`` if it has one)."""
        if not all(hasattr(frame, a) for a in ("ids", "xy", "yaw")):
            raise ValueError(f"update takes a frame with ids, xy and yaw (a Frame); got {type(frame).__name__}")
        where = getattr(frame, "timestamp", None)
        try:
            n = np.shape(frame.xy)[0] if np.ndim(frame.xy) else None
        except ValueError:      # ragged positions: check_positions, below, says what is wrong
            n = None
        ids = self._admit(where, np.asarray(frame.ids).reshape(-1), n=n)
        try:
            xy, yaw = check_positions(frame.xy, frame.yaw, check_units=False)
        except ValueError as e:
            raise ValueError(f"frame {where!r}: {e}") from None
        self._check_units(where, frame, xy, yaw)
        average, averaged = self._average, False
        if self._gap and average is not None:
            average = InputAverage(self.average)    # nothing from before the gap, kept once the frame is
        try:
            if average is not None:
                xy, yaw = average.update(ids, xy, yaw, where=f"frame {where!r}", check_units=False)
                averaged = True
            out = self._detect(where, ids, xy, yaw)
        except BaseException:
            if averaged and average is self._average:   # a frame the detector refuses leaves nothing in it
                self._average.undo()
            raise
        self._average = average
        return out

    def _detect(self, where, ids, xy, yaw) -> TrackedFrame:
        """:meth:`update` of a frame whose ids and values are checked and averaged: the
        detector, then :meth:`_observe`."""
        order = np.argsort(ids, kind="stable")
        if np.any(order != np.arange(len(ids))):
            # people by id: GCFF's graph cut, and so the pair detector, can answer otherwise
            # for the same people in another order (benchmarks/person_order.py)
            ids, xy, yaw = [ids[k] for k in order], xy[order], yaw[order]
        from .datasets import Frame

        # duplicate tracks (merge_within): the detector sees each person once, under their lowest id
        keep = np.arange(len(ids)) if self.merge_within is None else _duplicate_of(xy, yaw, self.merge_within)
        kept = np.flatnonzero(keep == np.arange(len(ids)))
        now = Frame(timestamp=where, ids=[ids[k] for k in kept], xy=xy[kept], yaw=yaw[kept], check_units=False)
        try:
            if self._online is not None:
                if self._online.detector is not self.detector:
                    raise ValueError("the tracker's detector was replaced after it was made with calibrate=True, "
                                     "whose cuts are the old detector's: make a new GroupTracker for the new one")
                groups, det = self._online.update(now), None
            elif isinstance(self.detector, Detector):    # the frame's units were checked above
                det = self.detector._predict_frame(now, T=self.T)
            else:                                        # any object with predict(xy, yaw, T=...)
                det = self.detector.predict(now.xy, now.yaw, T=self.T)
            if det is not None and self.margin and "affinity" not in det.extras:
                raise ValueError(f"margin needs the detector's pair probabilities (extras['affinity'], as the pair "
                                 f"detector gives them); {type(self.detector).__name__}'s detection has none")
        except ValueError as e:   # the same kind (a SlotError stays one), now naming the frame
            try:
                named = type(e)(f"frame {where!r}: {e}")
            except TypeError:
                named = ValueError(f"frame {where!r}: {e}")
            raise named from None
        if det is not None and self.margin:     # the hysteresis on the pairs of the people the detector saw
            groups = self._affinity_groups(where, now.ids, det.extras["affinity"])
        elif det is not None:
            groups = [tuple(now.ids[p] for p in g) for g in det.groups]
        if len(kept) < len(ids):    # each duplicate into its person's group
            also = {}
            for p in np.flatnonzero(keep != np.arange(len(ids))):
                also.setdefault(ids[keep[p]], []).append(ids[p])
            groups = [tuple(g) + tuple(d for m in g for d in also.get(m, ())) for g in groups]
        return self._observe(where, ids, [g for g in groups if len(g) >= 2])

    def _check_units(self, where, frame, xy, yaw) -> None:
        """Warn (a UnitsWarning naming the frame) the first time a frame's raw positions or
        orientations look like the wrong unit, and not again: a tracker's input keeps its
        units from frame to frame. A :class:`~ospace_lib.Frame` was checked when it was
        built (and a file's frames once for the whole file)."""
        if self._units_warned or getattr(frame, "units_checked", False):
            return
        problems = units_problems(xy, yaw)
        if problems:
            self._units_warned = True
            warnings.warn(f"frame {where!r}: " + "; ".join(problems.values()) + " (said once a tracker)",
                          UnitsWarning, stacklevel=_stacklevel_outside_library())

    def observe_affinity(self, timestamp, ids, affinity) -> TrackedFrame:
        """Track one frame from the wrapped detector's pair probabilities ``affinity``
        (P, P), rows in the order of ``ids``: the hysteresis (``margin``), the detector's
        clustering, then :meth:`observe`. With ``margin=0`` the groups are the detector's own."""
        if not hasattr(self.detector, "groups_from_affinity"):
            raise ValueError(f"frame {timestamp!r}: observe_affinity needs a detector that clusters pair "
                             f"probabilities (groups_from_affinity, as the pair detector has); "
                             f"{type(self.detector).__name__} has none")
        return self._observe_affinity(timestamp, self._admit(timestamp, ids), affinity)

    def _observe_affinity(self, timestamp, ids, affinity) -> TrackedFrame:
        """:meth:`observe_affinity` of a frame whose ``ids`` :meth:`_admit` has passed."""
        return self._observe(timestamp, ids, self._affinity_groups(timestamp, ids, affinity))

    def _affinity_groups(self, timestamp, ids, affinity) -> list:
        """The groups (tuples of ``ids``) of pair probabilities ``affinity`` whose rows are
        ``ids``: the hysteresis (``margin``), then the detector's clustering."""
        A = np.array(affinity, dtype=float)
        if A.shape != (len(ids), len(ids)):
            raise ValueError(f"frame {timestamp!r}: affinity has shape {A.shape}, expected ({len(ids)}, {len(ids)})")
        if not np.all(np.isfinite(A)):
            raise ValueError(f"frame {timestamp!r}: affinity has NaN or infinite entries")
        # what every pair detector gives: probabilities, the same both ways
        if A.size and (A.min() < 0 or A.max() > 1):
            raise ValueError(f"frame {timestamp!r}: affinity holds values outside [0, 1] "
                             f"({A.min():g} to {A.max():g}); it is a matrix of pair probabilities")
        if not np.allclose(A, A.T, rtol=0, atol=1e-6):
            raise ValueError(f"frame {timestamp!r}: affinity is not symmetric (the largest difference between "
                             f"A[i, j] and A[j, i] is {np.abs(A - A.T).max():g}); a pair has one probability")
        self._after_gap()
        if self.margin:
            A = self._hysteresis(ids, A)
        return [tuple(ids[p] for p in g) for g in self.detector.groups_from_affinity(A, T=self.T)]

    def observe(self, timestamp, ids, groups) -> TrackedFrame:
        """Track one frame whose groups are already known: ``ids``, everyone present
        (tracker ids), and ``groups``, sequences of those ids (say, another detector's
        output; a group of one is someone alone). :meth:`update` is ``observe`` on the
        wrapped detector's groups. Such a frame has no pair probabilities, so the
        hysteresis (``margin``) takes the next frame's as they are."""
        out = self._observe(timestamp, self._admit(timestamp, ids), groups)
        self._linked = self._seen = np.zeros(0, dtype=np.int64)
        return out

    def _observe(self, timestamp, ids, groups) -> TrackedFrame:
        """:meth:`observe` of a frame whose ``ids`` :meth:`_admit` has passed (each frame's
        ids are checked once, however it came in)."""
        here = set(ids)
        groups = list(groups) if hasattr(groups, "__iter__") and not isinstance(groups, (str, bytes)) else None
        if groups is None or not all(hasattr(g, "__iter__") and not isinstance(g, (str, bytes)) for g in groups):
            raise ValueError(f"frame {timestamp!r}: groups must be a sequence of groups of ids")
        try:
            groups = [tuple(sorted(person_ids(g))) for g in groups]
        except ValueError as e:
            raise ValueError(f"frame {timestamp!r}: {e}") from None
        # a group of one is someone alone; the rest by members, so that ids go the same way
        # whichever order the groups were listed in (an even split: the old id to the lower ids)
        groups = sorted(g for g in groups if len(g) >= 2)
        for g in groups:
            if not set(g) <= here:
                raise ValueError(f"frame {timestamp!r}: group {list(g)} has people not in the frame's ids")
        twice = repeated_members(groups)
        if twice:
            raise ValueError(f"frame {timestamp!r}: person(s) {twice} in more than one group; "
                             "each person belongs to one group at most")
        self._after_gap()
        if self.smooth > 1:
            groups = self._smoothed(ids, groups)
        return self._assign(timestamp, groups)

    def run(self, frames) -> list:
        """:meth:`update` on each frame in order (a Dataset or a sequence of frames)."""
        return [self.update(f) for f in as_frames(frames)]

    # ------------------------------------------------------------------ hysteresis
    def _hysteresis(self, ids, A) -> np.ndarray:
        cut = self.detector.cut(self.T)
        a, b = triu_pairs(len(ids))
        # ids of any size: each gets a small code on first sight, one key per pair of codes
        idv = np.array([self._code.setdefault(i, len(self._code)) for i in ids], dtype=np.int64)
        lo, hi = np.minimum(idv[a], idv[b]), np.maximum(idv[a], idv[b])
        key = (lo << 32) + hi
        p = A[a, b]
        seen = np.isin(key, self._seen)
        linked = np.isin(key, self._linked)
        hold = seen & linked & (p <= cut) & (p > cut - self.margin)      # stays linked
        keep_apart = seen & ~linked & (p > cut) & (p < cut + self.margin)  # stays apart
        q = p.copy()
        q[hold] = cut + 1e-6
        q[keep_apart] = cut - 1e-6
        A[a, b] = A[b, a] = q
        self._seen = np.sort(key)
        self._linked = np.sort(key[q > cut])
        return A

    # ------------------------------------------------------------------ smoothing
    def _smoothed(self, ids, groups) -> list:
        together = {(a, b) for g in groups for x, a in enumerate(g) for b in g[x + 1:]}
        present = sorted(ids)
        here = set(present)
        # pairs with a history or together now; a pair not both here keeps its votes and
        # state (a dropout is no vote) until the two have been apart for the whole window
        state = set()
        for key in list(self._votes):
            if key[0] in here and key[1] in here:
                self._away.pop(key, None)
                continue
            away = self._away.get(key, 0) + 1
            if away >= self.smooth:
                del self._votes[key]
                self._away.pop(key, None)
            else:
                self._away[key] = away
                if key in self._state:
                    state.add(key)
        for key in together:
            self._votes.setdefault(key, deque(maxlen=self.smooth))
        for key, votes in list(self._votes.items()):
            if key in self._away:
                continue
            votes.append(1 if key in together else 0)
            yes = sum(votes)
            no = len(votes) - yes
            if key in self._state:
                keep = no < self.k
            else:
                keep = yes >= self.k
            if keep:
                state.add(key)
            elif yes == 0:
                del self._votes[key]  # apart in the whole window: nothing to remember
        self._state = state
        index = {p: n for n, p in enumerate(present)}
        linked = [key for key in state if key not in self._away]
        a = [index[x] for x, _ in linked]
        b = [index[y] for _, y in linked]
        comp = components(len(present), a, b)
        out = {}
        for p, c in zip(present, comp.tolist()):
            out.setdefault(c, []).append(p)
        return [tuple(g) for g in out.values() if len(g) >= 2]

    # ------------------------------------------------------------------ ids and events
    def _assign(self, timestamp, groups) -> TrackedFrame:
        if _time_key(timestamp) is not None:
            # a 0-d array's value, not the array: a caller may refill one buffer every frame
            self._last = scalar_timestamp(timestamp)
        cur = [frozenset(g) for g in groups]
        pending, self._pending = self._pending, []
        pairs = []
        for pi, (gid, pm) in enumerate(self._prev):
            for ci, cm in enumerate(cur):
                inter = len(pm & cm)
                if inter:
                    jac = inter / len(pm | cm)
                    if jac >= self.min_overlap:
                        pairs.append((-jac, -inter, gid, ci, pi))
        pairs.sort()
        taken_prev, match = set(), {}
        for _, _, gid, ci, pi in pairs:
            if pi in taken_prev or ci in match:
                continue
            taken_prev.add(pi)
            match[ci] = pi
        # groups missing for fewer than ``memory`` frames: their ids wait for them
        back = {}
        if self.memory:
            cand = []
            for mi, (gid, pm, _) in enumerate(self._missing):
                for ci, cm in enumerate(cur):
                    if ci not in match:
                        jac = len(pm & cm) / len(pm | cm)
                        if jac >= self.min_overlap:
                            cand.append((-jac, -len(pm & cm), gid, ci, mi))
            taken = set()
            for _, _, gid, ci, mi in sorted(cand):
                if mi in taken or ci in match or ci in back:
                    continue
                taken.add(mi)
                back[ci] = mi
        events, out, nxt = pending, [], []
        for ci, cm in enumerate(cur):
            members = tuple(sorted(cm))
            if ci in match or ci in back:
                gid, pm = self._prev[match[ci]] if ci in match else self._missing[back[ci]][:2]
                for p in sorted(cm - pm):
                    events.append({"type": "joined", "group": gid, "person": p})
                for p in sorted(pm - cm):
                    events.append({"type": "left", "group": gid, "person": p})
            else:
                gid = self._next_id
                self._next_id += 1
                events.append({"type": "formed", "group": gid, "members": list(members)})
            out.append(TrackedGroup(gid, members))
            nxt.append((gid, cm))
        missing = []
        for mi, (gid, pm, n) in enumerate(self._missing):
            if mi not in back.values():
                missing.append((gid, pm, n + 1))
        for pi, (gid, pm) in enumerate(self._prev):
            if pi not in taken_prev:
                missing.append((gid, pm, 1))
        self._missing = []
        for gid, pm, n in missing:
            if n > self.memory:
                events.append(_dissolved(gid, pm))
            else:
                self._missing.append((gid, pm, n))
        self._prev = nxt
        out.sort(key=lambda g: g.members)
        return TrackedFrame(timestamp, out, events)


def id_switches(tracked, gap: int = 30) -> int:
    """How often a group's id changes while its members do not: the times a set of
    members comes back (within ``gap`` frames of when it was last seen) under another
    id than it last had."""
    last = {}  # members -> (frame index, id)
    n = 0
    for t, fr in enumerate(tracked):
        for g in fr.groups:
            seen = last.get(g.members)
            if seen is not None and t - seen[0] <= gap and seen[1] != g.id:
                n += 1
            last[g.members] = (t, g.id)
    return n


def track_records(detector, frames, smooth=0, T=None, memory=0, margin=0.0, average=0, calibrate=False,
                  max_gap=None, merge_within=None) -> list:
    """The JSON records of :class:`GroupTracker` over ``frames``."""
    return [fr.record() for fr in GroupTracker(detector, smooth=smooth, T=T, memory=memory, margin=margin,
                                               average=average, calibrate=calibrate, max_gap=max_gap,
                                               merge_within=merge_within).run(frames)]


# ---------------------------------------------------------------------- command line


def add_parser(sub) -> None:
    """The ``track`` subcommand of ``python -m ospace_lib``."""
    t = sub.add_parser("track", help="track groups over every frame, one JSON line each (ids and events)")
    t.add_argument("--data", required=True, help="dataset name or folder")
    t.add_argument("--out", required=True, help="output .jsonl file")
    t.add_argument("--average", type=int, default=0,
                   help="average each person's position and orientation over the last N frames first (0: none)")
    t.add_argument("--calibrate", action="store_true",
                   help="the pair detector in a new room: re-choose its cut from the frames seen so far, no labels")
    t.add_argument("--smooth", type=int, default=0, help="causal smoothing window in frames (0: none)")
    t.add_argument("--margin", type=float, default=0.0,
                   help="hysteresis on the pair detector's probabilities, e.g. 0.1 (0: none)")
    t.add_argument("--memory", type=int, default=0,
                   help="frames a missing group keeps its id before it is dissolved (0: none)")
    t.add_argument("--max-gap", type=float, default=None,
                   help="a frame more than this after the last one (in the timestamps' unit) starts the tracker afresh")
    t.add_argument("--merge-within", type=float, default=None,
                   help="tracks closer than this many metres, facing alike, are one person tracked twice (e.g. 0.1)")
    t.add_argument("--annotated-only", action="store_true", help="only the annotated frames (default: every frame)")
    t.add_argument("--method", default="affinity",
                   help="gcff (the dataset's published setting, or --stride and --mdl), or a pretrained name or "
                        "checkpoint (default: affinity)")
    t.add_argument("--stride", type=float, default=None, help="gcff: o-space stride in metres")
    t.add_argument("--mdl", type=float, default=None, help="gcff: label cost in square metres")
    t.add_argument("--tuned-for", choices=["2/3", "1"], default=None, help="decisions tuned for this T")
    t.add_argument("--angle", choices=["head", "body"], default="head", help="SALSA: which orientation")
    t.set_defaults(func=cmd_track)


def _detector(method, ds, stride=None, mdl=None):
    from .datasets import DatasetError

    if method == "gcff":
        from .baselines.gcff import GCFF
        from .reference import FIXED_GCFF

        stride = ds.stride if stride is None else stride
        mdl = ds.mdl if mdl is None else mdl
        if stride is None or mdl is None:
            raise DatasetError(f"{ds.name} has no published GCFF parameters (settings_gc.mat); give --stride and "
                               f"--mdl (in a new room, say Cocktail Party's --stride {FIXED_GCFF['stride']} --mdl "
                               f"{FIXED_GCFF['mdl']}), or use --method affinity")
        try:
            return GCFF(stride=stride, mdl=mdl)
        except ValueError as e:
            raise DatasetError(f"--stride/--mdl: {e}") from None
    if stride is not None or mdl is not None:
        raise DatasetError(f"--stride and --mdl set GCFF's parameters; --method {method} has none")
    from .registry import load_name_or_file

    return load_name_or_file(method)


#: The ``track`` option of each GroupTracker parameter it sets.
_TRACK_OPTIONS = {"smooth": "--smooth", "memory": "--memory", "margin": "--margin", "average": "--average",
                  "calibrate": "--calibrate", "T": "--tuned-for", "max_gap": "--max-gap",
                  "merge_within": "--merge-within"}


def _as_option(e: ParameterError) -> str:
    """The message of a tracker's parameter error in the words of ``track``'s options."""
    msg, name = str(e), e.parameter
    option = _TRACK_OPTIONS.get(name)
    if option is None:
        return msg
    return option + msg[len(name):] if msg.startswith(name + " ") else f"{option}: {msg}"


def cmd_track(args) -> None:
    from .datasets import DatasetError, load_dataset

    ds = load_dataset(args.data, annotated_only=args.annotated_only, angle=args.angle)
    det = _detector(args.method, ds, args.stride, args.mdl)
    if hasattr(det, "check_room"):     # a detector of one room's coordinates: the recording's room
        try:
            det.check_room(ds.extent)
        except ValueError as e:
            raise DatasetError(f"{ds.path or ds.name}: {e}") from None
    if args.tuned_for and not hasattr(det, "thresholds_") and not hasattr(det, "decoders"):
        raise DatasetError(f"--tuned-for picks a detector's decisions for a T; {type(det).__name__} has one "
                           "setting for both")
    try:
        tracker = GroupTracker(det, smooth=args.smooth, T=args.tuned_for, memory=args.memory, margin=args.margin,
                               average=args.average, calibrate=args.calibrate, max_gap=args.max_gap,
                               merge_within=args.merge_within)
    except ParameterError as e:   # the parameter's own option, where the command line has one
        raise DatasetError(_as_option(e)) from None
    try:
        out = check_output_path(args.out, ds.source_files() + [args.method])    # --method: maybe a checkpoint
    except ValueError as e:
        raise DatasetError(str(e)) from None
    with output_file(out) as fh:        # all or nothing: a frame refused leaves an earlier file as it was
        for f in ds.frames:
            try:
                rec = tracker.update(f).record()
            except ValueError as e:   # one line that names the recording (and, from update, the frame)
                raise DatasetError(f"{ds.path or ds.name}: {e}") from None
            fh.write(json.dumps(rec) + "\n")
    print(f"wrote {len(ds.frames)} frames to {out}", file=sys.stderr)
    line = ds.notes_line()
    if line:
        print(line, file=sys.stderr)
