"""The field's standard group-detection score (GCFF's ``ff_evalgroups``).

Singletons are dropped from both sides. A detected group matches a true group when
``|intersection| / max(|true|, |detected|) >= T``. Per frame, precision = TP/(TP+FP) and
recall = TP/(TP+FN), with the published conventions for empty sides:

=================  ==============  =========  ======
true groups        detected        precision  recall
=================  ==============  =========  ======
none               none            1          1
some               none            1          0
none               some            0          1
=================  ==============  =========  ======

Precision and recall are averaged over frames; F1 = 2PR/(P+R) of the averages.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from typing import Sequence

import numpy as np

from .validation import person_ids

__all__ = ["T_CARD", "T_ALL", "FrameCounts", "Score", "match_frame", "f1_at", "score_frames", "score_both", "hindsight_choice"]

#: The two standard tolerance thresholds.
T_CARD = Fraction(2, 3)
T_ALL = Fraction(1)


def _snap(x) -> Fraction:
    """A decimal threshold as the simple fraction it rounds (0.667 and 0.6667 are 2/3)."""
    fr = Fraction(x).limit_denominator(12)
    return fr if abs(float(fr) - float(x)) < 1e-3 else Fraction(x)


def _parse_T(T) -> Fraction:
    """A match threshold as an exact fraction, however it is spelled: ``"2/3"``, ``"T=2/3"``,
    ``Fraction(2, 3)``, or a decimal near a simple fraction (``0.667``, ``"0.667"``,
    ``np.float32(2 / 3)``), which means that fraction. Anything else: a ValueError."""
    bad = ValueError(f"T must be a number in (1/2, 1] such as '2/3' or 1, got {T!r}")
    if isinstance(T, (bool, np.bool_)) or T is None:
        raise bad
    if isinstance(T, str):
        s = T.strip()
        s = s[2:] if s.upper().startswith("T=") else s
        try:
            fr = Fraction(s)
        except (ValueError, ZeroDivisionError):
            raise bad from None
        return fr if "/" in s else _snap(fr)
    if isinstance(T, (Fraction, numbers.Integral)):
        return Fraction(T)
    if isinstance(T, (numbers.Real, Decimal)):
        if not np.isfinite(float(T)):
            raise bad
        return _snap(T if isinstance(T, Decimal) else float(T))
    raise bad


def _clean(groups) -> list[frozenset]:
    out = []
    for g in groups or ():
        g = person_ids(g)
        s = frozenset(g)
        if len(s) != len(g):
            raise ValueError(f"group {g} lists a person twice")
        if len(s) >= 2:
            out.append(s)
    return out


@dataclass(frozen=True)
class FrameCounts:
    """Per-frame matching result."""

    tp: int
    fp: int
    fn: int

    @property
    def precision(self) -> float:
        if self.tp + self.fp == 0:  # nothing detected: 1 (with or without true groups)
            return 1.0
        return self.tp / (self.tp + self.fp)

    @property
    def recall(self) -> float:
        if self.tp + self.fn == 0:  # no true groups: 1 (with or without detections)
            return 1.0
        return self.tp / (self.tp + self.fn)


def match_frame(true_groups, detected_groups, T=T_CARD) -> FrameCounts:
    """TP, FP and FN of one frame at tolerance ``T`` (singletons ignored on both sides).

    A true group counts as found (TP) when some detected group overlaps it by at least
    ``T``; every detected group that matches no true group is a false positive. Since
    groups are disjoint and T > 1/2, a match is one-to-one.
    """
    Tf = _parse_T(T)
    if not (Fraction(1, 2) < Tf <= 1):
        raise ValueError(f"T must be in (1/2, 1], got {T}")
    gt, det = _clean(true_groups), _clean(detected_groups)
    tp = 0
    matched_det = set()
    for g in gt:
        for j, d in enumerate(det):
            if j in matched_det:
                continue
            inter = len(g & d)
            if Fraction(inter, max(len(g), len(d))) >= Tf:
                tp += 1
                matched_det.add(j)
                break
    return FrameCounts(tp=tp, fp=len(det) - tp, fn=len(gt) - tp)


@dataclass(frozen=True)
class Score:
    """Precision and recall averaged over frames, and their F1."""

    precision: float
    recall: float
    frames: int

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 0.0 if p + r == 0 else 2 * p * r / (p + r)

    def as_dict(self, ndigits: int | None = None) -> dict:
        d = {"precision": self.precision, "recall": self.recall, "f1": self.f1}
        return {k: round(v, ndigits) for k, v in d.items()} if ndigits is not None else d

    def __repr__(self):
        return f"Score(P={self.precision:.3f}, R={self.recall:.3f}, F1={self.f1:.3f}, frames={self.frames})"


def score_frames(true_groups: Sequence, detected_groups: Sequence, T=T_CARD) -> Score:
    """Score a sequence of frames: one list of true groups and one of detected groups each."""
    if len(true_groups) != len(detected_groups):
        raise ValueError(f"{len(true_groups)} true frames but {len(detected_groups)} detected frames")
    if len(true_groups) == 0:
        raise ValueError("no frames to score")
    counts = [match_frame(g, d, T) for g, d in zip(true_groups, detected_groups)]
    p = float(np.mean([c.precision for c in counts]))
    r = float(np.mean([c.recall for c in counts]))
    return Score(precision=p, recall=r, frames=len(counts))


def f1_at(true_groups: Sequence, detected_groups: Sequence, T=T_CARD) -> float:
    """F1 of :func:`score_frames` at tolerance ``T``."""
    return score_frames(true_groups, detected_groups, T).f1


def score_both(true_groups: Sequence, detected_groups: Sequence) -> dict[str, Score]:
    """Scores at the two standard thresholds, keyed ``"T=2/3"`` and ``"T=1"``."""
    return {
        "T=2/3": score_frames(true_groups, detected_groups, T_CARD),
        "T=1": score_frames(true_groups, detected_groups, T_ALL),
    }


def hindsight_choice(true_groups: Sequence, candidates: Sequence, T=T_CARD) -> tuple[list[int], Score]:
    """The best of several candidate detections per frame, chosen knowing the truth.

    An upper bound for any method that picks one of these candidates in each frame (a
    parameter setting of GCFF, a cut of a tree): it tells how much a better *choice*
    could gain, not what a detector achieves. Never use it to report a result.

    Parameters
    ----------
    true_groups : sequence
        One list of true groups per frame.
    candidates : sequence
        One sequence of candidate detections per frame (each a list of groups).
    T : tolerance

    Returns
    -------
    choice : list of int
        Per frame, the index of the candidate with the highest precision + recall (the
        first on ties), so the mean precision + mean recall is the highest these
        candidates allow.
    score : Score
        The score of those choices.
    """
    if len(true_groups) != len(candidates):
        raise ValueError(f"{len(true_groups)} true frames but candidates for {len(candidates)} frames")
    choice, chosen = [], []
    for k, (truth, cands) in enumerate(zip(true_groups, candidates)):
        cands = list(cands)
        if not cands:
            raise ValueError(f"frame {k} has no candidate detections")
        gain = [(c.precision + c.recall) for c in (match_frame(truth, d, T) for d in cands)]
        best = int(np.argmax(gain))
        choice.append(best)
        chosen.append(cands[best])
    return choice, score_frames(true_groups, chosen, T)
