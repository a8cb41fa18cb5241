"""Shared pieces of the experiments: named splits and the room map of a dataset."""

from __future__ import annotations

import re

from ..datasets import seq_split, sequential_folds

__all__ = ["split_parts", "part_frames", "dante_folds", "dataset_room_image", "ROOM_PX_PER_M"]

ROOM_PX_PER_M = 32


def dante_folds(n: int, k: int = 5) -> list[dict[str, list]]:
    """DANTE's ``k`` sequential folds: validation sandwiches the test block.

    Fold ``i`` tests on the i-th contiguous block (as :func:`~ospace_lib.datasets.sequential_folds`).
    Its validation frames are as many as a block holds (its even part, ``v = 2 * (b // 2)``
    for a block of ``b``): the ``v/2`` frames just before the test block and the ``v/2``
    just after it; the first fold takes all ``v`` after, the last all ``v`` before. Every
    other frame trains. Cocktail Party's 320 frames: test blocks of 64, 64 validation
    frames (32 + 32), 192 training frames, as DANTE's ``build_dataset.py`` cuts them.

    Returns, per fold, ``{"test": slice, "val": [slice, ...], "train": [slice, ...]}``
    (validation is two pieces for the middle folds, so it is always a list).
    """
    if k < 3 or n < 2 * k:
        raise ValueError(f"need k >= 3 and at least 2k frames, got k={k}, n={n}")
    edges = [int(round(i * n / k)) for i in range(k + 1)]
    out = []
    for i in range(k):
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
        f = (dante_folds(n, k) if m.group(2) else sequential_folds(n, k))[i - 1]
        return {"train": f["train"], "val": f["val"], "test": f["test"]}
    raise ValueError(f"unknown split {split!r}: use seq80, cv5-fold1 .. cv5-fold5 or cv5-dante-fold1 .. cv5-dante-fold5")


def part_frames(frames, part) -> list:
    """The frames of one part of a split: ``part`` a slice or a list of slices."""
    frames = list(getattr(frames, "frames", frames))
    if isinstance(part, slice):
        return frames[part]
    return [f for sl in part for f in frames[sl]]


def dataset_room_image(dataset, train_frames, px_per_m: float = ROOM_PX_PER_M):
    """The overhead map of a dataset's room: walls on its extent, and the floor nobody
    stands on in the training frames (see :func:`ospace_lib.room.cocktail_party_room`)."""
    from ..room import cocktail_party_room, render_map

    return render_map(cocktail_party_room(list(train_frames), dataset.extent), px_per_m)
