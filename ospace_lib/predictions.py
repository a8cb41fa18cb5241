"""Prediction files: one JSON line per frame, ``{"timestamp": ..., "groups": [[id, ...], ...]}``.

Timestamps are written exactly as the dataset spells them, so that a prediction file
can be matched back to the annotated frames and re-scored at any time.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .datasets import Dataset
from .groups import repeated_members
from .metrics import score_both
from .validation import output_file, timestamp_value

__all__ = ["PredictionError", "write_predictions", "read_predictions", "groups_for_frames", "stray_records",
           "score_prediction_file", "parse_frames", "check_frames"]


class PredictionError(ValueError):
    """A prediction file is unreadable or does not cover the frames to score."""


def _key(ts):
    """Timestamps compare as numbers (1.0 == 1, and "1" == 1: a number written as text is
    the same moment), exactly (as decimals, so that long integer timestamps stay apart),
    anything else as text."""
    v = timestamp_value(ts)
    return v if v is not None and v.is_finite() else str(ts)


def write_predictions(path, frames: Sequence, groups: Sequence[Sequence[Sequence[int]]]) -> Path:
    """Write one line per frame, in the given (time) order; groups of two or more only."""
    if len(frames) != len(groups):
        raise ValueError(f"{len(frames)} frames but {len(groups)} group lists")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with output_file(path) as fh:
        for f, gs in zip(frames, groups):
            clean = [sorted(int(m) for m in g) for g in gs if len(g) >= 2]
            clean.sort()
            fh.write(json.dumps({"timestamp": f.timestamp, "groups": clean}) + "\n")
    return path


def read_predictions(path) -> dict:
    """Read a prediction file into ``{timestamp key: [group tuples]}``."""
    path = Path(path)
    if path.is_dir():
        raise PredictionError(f"{path}: is a folder; give the prediction file (.jsonl) itself")
    if not path.exists():      # a pipe or /dev/stdin reads as a file does
        raise PredictionError(f"{path}: prediction file not found")
    out = {}
    try:
        with open(path, encoding="utf-8-sig") as fh:
            lines = list(enumerate(fh, 1))
    except UnicodeDecodeError as e:
        raise PredictionError(f"{path}: not a text file of JSON lines ({e})") from None
    for n, line in lines:
        if not line.strip():
            continue
        where = f"{path}: line {n}"
        try:
            rec = json.loads(line)
            ts, gs = rec["timestamp"], rec["groups"]
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise PredictionError(f"{where}: not a prediction record ({type(e).__name__}: {e})") from None
        groups = _check_groups(gs, where)
        if isinstance(ts, bool) or not isinstance(ts, (int, float, str)) or (
                isinstance(ts, float) and not math.isfinite(ts)):
            raise PredictionError(f"{where}: timestamp {ts!r} is neither a finite number nor a string")
        k = _key(ts)
        if k in out:
            raise PredictionError(f"{where}: timestamp {ts} appears twice")
        out[k] = groups
    return out


def _check_groups(gs, where) -> list:
    """A record's ``groups`` as tuples of int ids: a list of lists of whole numbers, each
    person in one group at most (as the annotations are). A group may also be the
    tracker's ``{"id": ..., "members": [...]}`` (``track``'s lines), so its output scores too."""
    if isinstance(gs, list):
        gs = [g["members"] if isinstance(g, dict) and "members" in g else g for g in gs]
    if not isinstance(gs, list) or not all(isinstance(g, list) for g in gs):
        raise PredictionError(f"{where}: groups must be a list of lists of person ids (or of the tracker's "
                              f"{{\"id\": ..., \"members\": [...]}}), got {gs!r}")
    for g in gs:
        if not g:
            raise PredictionError(f"{where}: an empty group ({gs!r}); a group lists its people "
                                  "(groups of one are allowed, and never count in the metric)")
        for m in g:
            if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m != int(m):
                raise PredictionError(f"{where}: person id {m!r} is not a whole number (in group {g!r})")
    groups = [tuple(int(m) for m in g) for g in gs]
    twice = repeated_members(groups)
    if twice:
        raise PredictionError(f"{where}: person(s) {twice} in more than one place ({gs!r}); "
                              "each person belongs to one group at most")
    return groups


def groups_for_frames(preds: dict, frames: Sequence, source="predictions") -> list:
    """The predicted groups of each frame, in order; every frame must be present."""
    missing = [f.timestamp for f in frames if _key(f.timestamp) not in preds]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise PredictionError(f"{source}: no prediction for {len(missing)} frame(s), timestamps "
                              f"{', '.join(map(str, missing[:3]))}{more}")
    out = []
    for f in frames:
        groups = preds[_key(f.timestamp)]
        present = set(np.asarray(f.ids).tolist())
        unknown = sorted({m for g in groups for m in g} - present)
        if unknown:
            more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
            raise PredictionError(f"{source}: frame {f.timestamp!r}: predicted person id(s) "
                                  f"{', '.join(map(str, unknown[:5]))}{more} are not among the frame's "
                                  f"{len(present)} people (predictions of another recording?)")
        out.append(groups)
    return out


def stray_records(preds: dict, frames: Sequence) -> list:
    """The timestamps of ``preds`` (from :func:`read_predictions`) that are none of
    ``frames``', in the file's order."""
    known = {_key(f.timestamp) for f in frames}
    return [k for k in preds if k not in known]


def parse_frames(spec: str | None) -> slice:
    """``"A:B"`` (a Python slice over the annotated frames) to a slice; None is all."""
    if spec is None or spec == "":
        return slice(None)
    parts = spec.split(":")
    if len(parts) != 2:
        raise ValueError(f"--frames must look like A:B, got {spec!r}")
    try:
        a, b = (int(p) if p.strip() else None for p in parts)
    except ValueError:
        raise ValueError(f"--frames must look like A:B with integers, got {spec!r}") from None
    return slice(a, b)


def check_frames(frames: slice, n: int, what: str = "--frames", of: str = "frames") -> slice:
    """``frames`` (from :func:`parse_frames`) unchanged if its bounds lie within ``n``
    frames (from ``-n`` to ``n``, as Python counts), else a ValueError naming ``what``
    and ``of`` (what the ``n`` frames are): a range past the end is a mistake to report,
    not one to clip silently."""
    bad = [v for v in (frames.start, frames.stop) if v is not None and not -n <= v <= n]
    if bad:
        a, b = ("" if v is None else v for v in (frames.start, frames.stop))
        raise ValueError(f"{what} {a}:{b} reaches past the {n} {of} (bounds run from {-n} to {n})")
    return frames


def score_prediction_file(dataset: Dataset, pred_file, frames: slice = slice(None)) -> dict:
    """Score a prediction file on ``dataset.frames[frames]``: ``{"frames", "T=2/3", "T=1"}``.

    Raises
    ------
    PredictionError
        If ``frames`` reaches past the dataset's frames or selects none, the file is
        malformed (naming its line) or lacks a frame.
    """
    try:
        check_frames(frames, len(dataset.frames), "frames", f"frames of {dataset.name}")
    except ValueError as e:
        raise PredictionError(str(e)) from None
    sel = dataset.frames[frames]
    if not sel:
        raise PredictionError(f"frames {frames.start}:{frames.stop} select no frame of {dataset.name} ({len(dataset)} frames)")
    det = groups_for_frames(read_predictions(pred_file), sel, source=str(pred_file))
    scores = score_both([f.groups for f in sel], det)
    a, b, _ = frames.indices(len(dataset.frames))
    return {"frames": [a, b], **{k: s.as_dict() for k, s in scores.items()}}
