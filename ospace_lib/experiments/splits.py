"""Shared pieces of the experiments: named splits and the room map of a dataset."""

from __future__ import annotations

import re

from ..datasets import seq_split, sequential_folds

__all__ = ["split_parts", "dataset_room_image", "ROOM_PX_PER_M"]

ROOM_PX_PER_M = 32


def split_parts(n: int, split: str) -> dict:
    """Frames of a named split: ``{"train": [slice, ...], "val": slice, "test": slice}``.

    ``seq80`` is the paper's sequential 80/10/10; ``cv5-fold<k>`` (k = 1..5) the k-th of
    five sequential folds (test fold k, validation next to it, the rest training).
    """
    if split == "seq80":
        s = seq_split(n)
        return {"train": [s["train"]], "val": s["val"], "test": s["test"]}
    m = re.fullmatch(r"cv(\d+)-fold(\d+)", split)
    if m:
        k, i = int(m.group(1)), int(m.group(2))
        if not 1 <= i <= k:
            raise ValueError(f"fold {i} of {k} does not exist (folds are numbered 1..{k})")
        f = sequential_folds(n, k)[i - 1]
        return {"train": f["train"], "val": f["val"], "test": f["test"]}
    raise ValueError(f"unknown split {split!r}: use seq80 or cv5-fold1 .. cv5-fold5")


def dataset_room_image(dataset, train_frames, px_per_m: float = ROOM_PX_PER_M):
    """The overhead map of a dataset's room: walls on its extent, and the floor nobody
    stands on in the training frames (see :func:`ospace_lib.room.cocktail_party_room`)."""
    from ..room import cocktail_party_room, render_map

    return render_map(cocktail_party_room(list(train_frames), dataset.extent), px_per_m)
