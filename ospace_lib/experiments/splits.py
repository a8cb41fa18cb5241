"""Shared pieces of the experiments: named splits and the room map of a dataset."""

from __future__ import annotations

import re

from ..datasets import seq_split, sequential_folds

__all__ = ["split_parts", "part_frames", "dante_folds", "dataset_room_image", "ROOM_PX_PER_M"]

ROOM_PX_PER_M = 32


def dante_folds(n: int, k: int = 5) -> list[dict[str, list]]:
    """DANTE's ``k`` sequential folds, validation sandwiching the test block:
    :func:`~ospace_lib.datasets.sequential_folds` with ``protocol="dante"``."""
    return sequential_folds(n, k, protocol="dante")


def split_parts(n: int, split: str) -> dict:
    """Frames of a named split: ``{"train": [slice, ...], "val": ..., "test": slice}``.

    ``seq80`` is the paper's sequential 80/10/10; ``cv5-fold<k>`` (k = 1..5) the k-th of
    five sequential folds (test fold k, validation the next block, the rest training);
    ``cv5-dante-fold<k>`` DANTE's protocol (:func:`dante_folds`: validation the frames
    just before and just after the test block). ``"val"`` is a slice, except for the
    DANTE folds, where it is a list of slices; :func:`part_frames` takes either.
    """
    if split == "seq80":
        s = seq_split(n)
        return {"train": [s["train"]], "val": s["val"], "test": s["test"]}
    m = re.fullmatch(r"cv(\d+)-(dante-)?fold(\d+)", split)
    if m:
        k, i = int(m.group(1)), int(m.group(3))
        if not 1 <= i <= k:
            raise ValueError(f"fold {i} of {k} does not exist (folds are numbered 1..{k})")
        f = sequential_folds(n, k, protocol="dante" if m.group(2) else "ours")[i - 1]
        return {"train": f["train"], "val": f["val"], "test": f["test"]}
    raise ValueError(f"unknown split {split!r}: use seq80, cv5-fold1 .. cv5-fold5 or cv5-dante-fold1 .. cv5-dante-fold5")


def part_frames(frames, part) -> list:
    """The frames of one part of a split: ``part`` a slice or a list of slices."""
    frames = list(getattr(frames, "frames", frames))
    if isinstance(part, slice):
        return frames[part]
    return [f for sl in part for f in frames[sl]]


def dataset_room_image(dataset, train_frames, px_per_m: float = ROOM_PX_PER_M, extent=None):
    """The overhead map of a dataset's room: walls on its extent (or ``extent``, the floor
    a heatmap covers), and the floor nobody stands on in the training frames (see
    :func:`ospace_lib.room.cocktail_party_room`)."""
    from ..room import cocktail_party_room, render_map

    return render_map(cocktail_party_room(list(train_frames), dataset.extent if extent is None else extent),
                      px_per_m)
