"""Duplicate tracks: one person tracked twice, a few centimetres apart, facing the same way.

A robot's people tracker can hold two tracks of one person for a while (a re-detection
before the old track is dropped, or two sensors' tracks of one body). To a detector the
two look like a pair standing shoulder to shoulder: a person alone becomes a group of two
that is not there (``benchmarks/duplicate_tracks.py``), and nothing in one frame tells a
duplicate from a companion. What does tell them apart is how close they are: two bodies
do not stand closer than a body's width. So tracks closer than ``within`` metres (default
:data:`DUPLICATE_WITHIN`, 0.1 m) whose orientations differ by less than ``facing``
(default :data:`DUPLICATE_FACING`, 30 degrees) are taken as one person:

* :func:`duplicate_of`: for each track, the track kept for its person (tracks joined
  through a chain of such pairs are one person; each keeps its first-listed track);
* :func:`predict_without_duplicates`: any detector run on the kept tracks, each
  duplicate then given its kept track's group (so a person alone stays alone, and a
  duplicate of a member is reported in the member's group, under its own id too).

:class:`~ospace_lib.tracking.GroupTracker` does the same with ``merge_within`` (``track
--merge-within``), keeping each person's lowest tracker id.

On the annotated frames of Cocktail Party, Coffee Break and SALSA no two people are that
close and that alike (the closest, two of SALSA's people 3.5 cm apart, face 57 degrees
apart; Coffee Break's closest pair facing the same way is 15 cm apart), so the defaults
merge nobody there. Cocktail Party's tracks between the annotated frames do hold a
duplicate: at the defaults, two track ids (199 and 201), 4 to 10 cm apart, are merged in
32 of its 25,052 tracked frames, all in the same 2.5 seconds.
"""

from __future__ import annotations

import numbers

import numpy as np

from .detection import Detection, Detector
from .neighbourhoods import close_pairs, components
from .validation import ParameterError, check_positions

__all__ = ["DUPLICATE_WITHIN", "DUPLICATE_FACING", "duplicate_of", "predict_without_duplicates"]

#: Tracks closer than this (metres) may be one person's: well under a body's width.
DUPLICATE_WITHIN = 0.1

#: ... when their orientations differ by less than this (radians; 30 degrees).
DUPLICATE_FACING = np.pi / 6


def check_merge(within, facing=DUPLICATE_FACING, name: str = "within") -> tuple[float, float]:
    """``within`` (metres, positive and finite) and ``facing`` (radians, in (0, pi]) as
    floats, or a :class:`~ospace_lib.validation.ParameterError` that names the parameter."""
    for value, what, top in ((within, name, np.inf), (facing, "facing", np.pi)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 < value <= top \
                or not np.isfinite(value):
            limit = "a positive finite number of metres" if top == np.inf else "an angle in (0, pi] radians"
            raise ParameterError(f"{what} must be {limit}, got {value!r}", what)
    return float(within), float(facing)


def duplicate_of(xy, yaw, within: float = DUPLICATE_WITHIN, facing: float = DUPLICATE_FACING) -> np.ndarray:
    """For each track of one frame, the index of the track kept for its person.

    Two tracks are one person when they are closer than ``within`` metres and their
    orientations differ by less than ``facing`` radians; tracks joined through a chain of
    such pairs are one person, and each person keeps their first-listed track.

    Parameters
    ----------
    xy : array (P, 2)
        Positions in metres.
    yaw : array (P,)
        Orientations in radians.
    within : float, default :data:`DUPLICATE_WITHIN`
    facing : float, default :data:`DUPLICATE_FACING`

    Returns
    -------
    ndarray of int (P,)
        ``keep[p] == p`` for a track kept, else the index of the track kept in its place
        (always a lower one).

    Examples
    --------
    >>> duplicate_of([[0, 0], [0.03, 0], [1.2, 0]], [0.0, 0.1, 3.1])
    array([0, 0, 2])
    """
    within, facing = check_merge(within, facing)
    xy, yaw = check_positions(xy, yaw)
    return _duplicate_of(xy, yaw, within, facing)


def _duplicate_of(xy, yaw, within: float, facing: float = DUPLICATE_FACING) -> np.ndarray:
    """:func:`duplicate_of` of checked arrays and parameters."""
    i, j, _ = close_pairs(xy, within)
    turn = np.abs((yaw[i] - yaw[j] + np.pi) % (2 * np.pi) - np.pi)
    same = turn < facing
    label = components(len(xy), i[same], j[same])
    first = np.unique(label, return_index=True)[1]    # labels count up in order of their first track
    return first[label].astype(np.int64)


def predict_without_duplicates(detector: Detector, xy, yaw, within: float = DUPLICATE_WITHIN,
                               facing: float = DUPLICATE_FACING, *, T=None) -> Detection:
    """``detector``'s groups of one frame, duplicate tracks (:func:`duplicate_of`) merged.

    The detector sees each person once (their first-listed track); every other track of
    theirs then gets the same group, or none when they are alone. The detection covers
    every track given: ``labels`` and ``groups`` index the frame's rows, a group's centre
    is the detector's, ``extras["duplicate_of"]`` is :func:`duplicate_of`'s answer, and a
    (P', P') ``extras["affinity"]`` of the kept tracks becomes (P, P), a duplicate taking
    its kept track's row (and probability 1 with it). Other extras are the detector's on
    the kept tracks.

    >>> import ospace_lib
    >>> det = ospace_lib.pretrained()
    >>> xy, yaw = [[0, 0], [0.03, 0], [4, 0], [5.2, 0]], [0.0, 0.0, 0.0, 3.14]
    >>> det.predict(xy, yaw).groups                            # the person and their duplicate
    [[0, 1], [2, 3]]
    >>> predict_without_duplicates(det, xy, yaw).groups
    [[2, 3]]
    """
    if not hasattr(detector, "predict"):
        raise ParameterError(f"detector must be a Detector, got {type(detector).__name__}", "detector")
    within, facing = check_merge(within, facing)
    xy, yaw = check_positions(xy, yaw)
    keep = _duplicate_of(xy, yaw, within, facing)
    P = len(xy)
    kept = np.flatnonzero(keep == np.arange(P))
    inner = detector.predict(xy[kept], yaw[kept], T=T)
    row = np.searchsorted(kept, keep)           # each track's row among the kept tracks
    inner_label = inner.labels[row]
    G = len(inner.groups)
    part = np.where(inner_label >= 0, inner_label, G + np.arange(P))
    extras = dict(inner.extras)
    if "affinity" in extras:
        extras["affinity"] = np.asarray(extras["affinity"])[np.ix_(row, row)]
    extras["duplicate_of"] = keep
    # a group's first track is its kept first member's (duplicates come after the track
    # kept for them), so the groups keep the detector's order, and its centres
    return Detection.from_partition(part, lambda groups: inner.centres[[int(inner_label[g[0]]) for g in groups]]
                                    .reshape(-1, 2), extras)
