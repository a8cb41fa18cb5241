"""The one detector contract: every group detector of the library answers the same way.

A detector (GCFF, the paper's heatmap network, the pair-affinity model, DANTE) is a
:class:`Detector`:

* ``det.predict(xy, yaw)`` takes one frame (positions ``(P, 2)`` in metres, orientations
  ``(P,)`` in radians) and returns a :class:`Detection`;
* ``det.predict_frames(frames)`` takes a :class:`~ospace_lib.Dataset` or a sequence of
  :class:`~ospace_lib.Frame` and returns each frame's groups as tuples of ids, the form
  the metric (:func:`~ospace_lib.metrics.score_frames`) and the prediction files take;
* ``det.T`` says which match threshold the detector's decisions were tuned for (``"2/3"``
  or ``"1"``, see :func:`t_key`); ``predict(..., T="1")`` overrides it for one call.

Bad input raises the same :class:`ValueError` from every detector
(:func:`~ospace_lib.validation.check_positions`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from .checkpoint import read_checkpoint, rebuild
from .groups import labels_to_groups
from .metrics import _parse_T
from .validation import check_positions, frame_positions, naming_frame

__all__ = ["Detection", "Detector", "T_KEYS", "t_key", "group_labels", "proposal_centres", "as_frames"]

#: The two match thresholds of the standard protocol, as the library spells them.
T_KEYS = ("2/3", "1")


def t_key(T) -> str:
    """The library's spelling of a match threshold: ``"2/3"`` or ``"1"``.

    Accepts every spelling the metric reads (:func:`~ospace_lib.metrics.match_frame`):
    ``"2/3"``, ``"1"``, ``"T=2/3"``, ``"T=1"``, :class:`~fractions.Fraction`, and numbers
    or decimal strings near 2/3 or 1 (``2 / 3``, ``0.667``, ``"0.667"``).

    Raises
    ------
    ValueError
        For any other threshold (the detectors are tuned for these two only), booleans included.
    """
    try:
        f = _parse_T(T)
    except ValueError:
        raise ValueError(f"T must be '2/3' or '1', got {T!r}") from None
    if f == Fraction(2, 3):
        return "2/3"
    if f == 1:
        return "1"
    raise ValueError(f"T must be '2/3' or '1', got {T!r}")


def group_labels(partition) -> tuple[np.ndarray, list[list[int]]]:
    """Contract labels and groups from a partition (every person a label, alone or not).

    Returns ``labels`` (P,) with ``-1`` for a person in no group of two or more and
    ``0..G-1`` otherwise, numbered in the order of the groups, and ``groups``: person
    indices ascending, groups ordered by their first member.
    """
    partition = np.asarray(partition).reshape(-1)
    groups = [list(g) for g in labels_to_groups(np.arange(len(partition)), partition)]
    labels = np.full(len(partition), -1, dtype=np.int64)
    for k, g in enumerate(groups):
        labels[g] = k
    return labels, groups


@dataclass(frozen=True, eq=False)
class Detection:
    """The groups a detector found in one frame.

    Attributes
    ----------
    labels : ndarray of int, shape (P,)
        ``k`` for a member of ``groups[k]``, ``-1`` for a person in no group.
    groups : list of list of int
        Person indices (rows of the frame's ``xy``) of each group of two or more,
        ascending (sorted on construction). Every detector builds its detections with
        :meth:`from_partition`, which orders the groups by their first member.
    centres : ndarray of float, shape (G, 2)
        Each group's o-space centre in the frame's coordinates (metres).
    extras : dict
        What else the detector computed: ``"heatmap"`` (the heatmap detectors' (ny, nx)
        o-space map), ``"affinity"`` (the pair detectors' (P, P) same-group
        probabilities), and so on.
    """

    labels: np.ndarray
    groups: list
    centres: np.ndarray
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        labels = np.asarray(self.labels, dtype=np.int64).reshape(-1)
        centres = np.asarray(self.centres, dtype=float).reshape(-1, 2)
        groups = [sorted(int(i) for i in g) for g in self.groups]
        if len(centres) != len(groups):
            raise ValueError(f"{len(groups)} groups but {len(centres)} centres")
        expect = np.full(len(labels), -1, dtype=np.int64)
        for k, g in enumerate(groups):
            if len(g) < 2 or min(g) < 0 or max(g) >= len(labels):
                raise ValueError(f"group {k} {g} is not two or more of the {len(labels)} people")
            expect[g] = k
        if not np.array_equal(expect, labels):
            raise ValueError("labels do not match the groups")
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "groups", groups)

    @classmethod
    def from_partition(cls, partition, centres_of, extras=None) -> "Detection":
        """A detection from partition labels; ``centres_of(groups)`` gives the (G, 2) centres."""
        labels, groups = group_labels(partition)
        return cls(labels=labels, groups=groups, centres=centres_of(groups), extras=dict(extras or {}))

    @property
    def n_people(self) -> int:
        return len(self.labels)

    def id_groups(self, ids) -> list[tuple[int, ...]]:
        """The groups as tuples of the people's ids, as :meth:`Detector.predict_frames` gives them."""
        ids = np.asarray(ids).reshape(-1)
        if len(ids) != self.n_people:
            raise ValueError(f"{len(ids)} ids for {self.n_people} people")
        return labels_to_groups(ids, self.labels)

    def __getitem__(self, key):
        # the dict that predict() used to return; one release of grace
        warnings.warn("det.predict(...)[key] is deprecated: use the Detection's attributes "
                      "(.labels, .groups, .centres, .extras)", DeprecationWarning, stacklevel=2)
        if key in ("labels", "groups", "centres"):
            return getattr(self, key)
        return self.extras[key]

    def __repr__(self):
        extra = f", extras={sorted(self.extras)}" if self.extras else ""
        return f"Detection(people={self.n_people}, groups={self.groups}{extra})"


def proposal_centres(xy, yaw, stride: float):
    """``centres_of`` for :meth:`Detection.from_partition`: the mean of each group's
    members' o-space proposals, ``stride`` metres in front of them."""
    prop = np.asarray(xy, float) + stride * np.c_[np.cos(yaw), np.sin(yaw)]
    return lambda groups: np.array([prop[g].mean(axis=0) for g in groups]).reshape(-1, 2)


def same_exactly(given, canonical) -> bool:
    """Whether ``given`` already is ``canonical``: equal, and tuples and numbers of the same types."""
    if isinstance(canonical, tuple):
        return (type(given) is tuple and len(given) == len(canonical)
                and all(same_exactly(a, b) for a, b in zip(given, canonical)))
    return type(given) is type(canonical) and given == canonical


class Detector:
    """What every group detector of the library is (see the module docstring).

    A subclass implements :meth:`_detect` on checked arrays and may override
    :meth:`predict_frames` where a batch is cheaper than a loop.
    """

    #: The match threshold decisions are tuned for (``"2/3"`` or ``"1"``).
    _T = "2/3"
    #: The ``kind`` of this detector's checkpoints (:mod:`ospace_lib.checkpoint`); None: it has none.
    CHECKPOINT_KIND = None

    @classmethod
    def load(cls, path):
        """Read a checkpoint of this detector's kind (a
        :class:`~ospace_lib.checkpoint.CheckpointError` if it is not one; nothing in it is
        executed); the subclass's ``from_checkpoint`` rebuilds the detector."""
        if cls.CHECKPOINT_KIND is None:
            raise TypeError(f"{cls.__name__} has no checkpoints")
        manifest, arrays = read_checkpoint(path, cls.CHECKPOINT_KIND)
        return rebuild(cls, manifest, arrays, path)

    @property
    def T(self) -> str:
        """Which match threshold this detector's decisions are tuned for (``"2/3"`` or ``"1"``).
        Set it to switch, e.g. ``det.T = "1"`` for exact groups."""
        return self._T

    @T.setter
    def T(self, value) -> None:
        self._T = self._check_T(t_key(value))

    def _check_T(self, T: str) -> str:
        """Refuse a T the detector has no setting for (subclasses with per-T settings)."""
        return T

    def _resolve_T(self, T) -> str:
        return self.T if T is None else self._check_T(t_key(T))

    def _detect(self, xy: np.ndarray, yaw: np.ndarray, T: str, room=None) -> Detection:
        raise NotImplementedError

    def predict(self, xy, yaw, *, T=None, room=None) -> Detection:
        """Groups in one frame.

        Parameters
        ----------
        xy : array (P, 2)
            Floor positions in metres, in one frame of the floor (x, y right-handed, as a
            map's east and north). Pass everyone the tracker sees: people out of reach of
            each other (6 m) change nothing of each other's groups (GCFF, the pair detector,
            DANTE), or are refused (the heatmap detectors' grid or canvas).
        yaw : array (P,)
            The direction each person faces, in radians counter-clockwise from the x axis
            (a person at ``xy`` looks along ``(cos yaw, sin yaw)``): a compass heading, measured
            clockwise from north, is ``pi / 2 - heading`` here.
        T : {"2/3", "1"}, optional
            Use the decisions tuned for this match threshold (default :attr:`T`).
        room : ndarray (H, W, 3) uint8, optional
            An overhead map of the room, for the detectors that read one.

        Returns
        -------
        Detection
        """
        xy, yaw = check_positions(xy, yaw)
        return self._detect(xy, yaw, self._resolve_T(T), room)

    def _predict_frame(self, frame, *, T=None, room=None) -> Detection:
        """:meth:`predict` of one frame (a :class:`~ospace_lib.Frame`, or anything with
        ``xy`` and ``yaw``), for the tracker: a Frame's units are not checked again (they
        were when it was built, and a file's frames once for the whole file)."""
        xy, yaw = frame_positions(frame)
        return self._detect(xy, yaw, self._resolve_T(T), room)

    def predict_frames(self, frames, *, T=None) -> list[list[tuple[int, ...]]]:
        """Each frame's groups as tuples of ids (two or more people).

        ``frames``: a :class:`~ospace_lib.Dataset` or a sequence of
        :class:`~ospace_lib.Frame` (or anything with ``ids``, ``xy`` and ``yaw``).
        """
        T = self._resolve_T(T)
        out = []
        for f in as_frames(frames):
            xy, yaw = frame_positions(f)
            with naming_frame(f):       # a frame the detector cannot take: which one
                out.append(self._detect(xy, yaw, T).id_groups(f.ids))
        return out


_ABSENT = object()


def as_frames(frames) -> list:
    """The frames of a Dataset, or of a sequence, as :class:`~ospace_lib.Frame` objects.

    Anything else with ``ids``, ``xy`` and ``yaw`` (``timestamp`` and ``groups`` if it has
    them), as attributes or as a mapping's keys, a robot's own record of a frame say,
    becomes a Frame, and so is checked as a Frame is: a ValueError names its timestamp when
    the positions are not finite or the ids do not match them.
    """
    from .datasets import Frame

    if (hasattr(frames, "xy") and hasattr(frames, "yaw")) or (isinstance(frames, Mapping) and "xy" in frames):
        raise ValueError("this takes a sequence of frames (a Dataset or a list of them), got one frame: "
                         "give [frame], or predict(frame.xy, frame.yaw) for its Detection")
    if hasattr(frames, "frames"):
        frames = frames.frames
    if isinstance(frames, (str, bytes)) or not hasattr(frames, "__iter__"):
        raise ValueError(f"this takes a sequence of frames (a Dataset or a list of them), got {type(frames).__name__}")
    out = []
    for k, f in enumerate(frames):
        if isinstance(f, Frame):
            out.append(f)
            continue
        # a record's fields: a mapping's keys (say, read from JSON), else its attributes
        get = f.get if isinstance(f, Mapping) else (lambda key, default=None, f=f: getattr(f, key, default))
        missing = [key for key in ("ids", "xy", "yaw") if get(key, _ABSENT) is _ABSENT]
        if missing:
            raise ValueError(f"frames[{k}] must have ids, xy and yaw; got {type(f).__name__} without {missing[0]!r}")
        out.append(Frame(timestamp=get("timestamp"), ids=get("ids"), xy=get("xy"), yaw=get("yaw"),
                         groups=get("groups")))
    return out
