"""What a tracker's duplicate track does: one person tracked twice, a few centimetres apart.

A robot's people tracker can hold two tracks of one person for a while (a re-detection
before the old track is dropped). Two "people" that close, facing the same way, look like
a pair in conversation. For every annotated frame with someone in no group, the script
adds a copy of the first such person ``--offset`` metres to their side (the same
orientation) and counts the frames where a detector then puts the person and their copy
together as a group of two: a phantom group. GCFF at Cocktail Party's setting and the
committed pair detector (``ospace_lib.pretrained()``).

Nothing in one frame tells a duplicate from a companion standing close, except how close:
:func:`ospace_lib.duplicates.predict_without_duplicates` (and ``GroupTracker(merge_within=...)``)
takes tracks closer than 0.1 m facing within 30 degrees as one person. The script runs each
detector that way too, and counts the frames whose groups then differ from the frame's
own groups without the copy (the copy counted in its person's group, or alone with them).

    python benchmarks/duplicate_tracks.py [--datasets CocktailParty SALSA] [--offset 0.03]

Not a test: about five seconds on the 2-core CPU.

Measured on the AMD machine (offset 0.03 m): of Cocktail Party's 117 frames with someone
alone, 75 get a phantom pair from the pair detector and 55 from GCFF; of SALSA's 22 such
frames (every 10th frame), 13 and 5. With the duplicates merged: no phantom pair, and the
groups of every frame are those of the frame without the copy, for both detectors.
"""

import argparse
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402


def with_copy(frame, offset: float):
    """``(xy, yaw, k)``: the frame's people and a copy of its first person in no group
    ``offset`` metres to that person's left, or None when everyone is in a group."""
    grouped = {int(i) for g in frame.groups if len(g) > 1 for i in g}
    alone = [k for k, i in enumerate(frame.ids) if int(i) not in grouped]
    if not alone:
        return None
    k = alone[0]
    side = np.array([-np.sin(frame.yaw[k]), np.cos(frame.yaw[k])])
    return np.r_[frame.xy, frame.xy[k:k + 1] + offset * side], np.r_[frame.yaw, frame.yaw[k]], k


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", nargs="+", default=["CocktailParty", "SALSA"])
    ap.add_argument("--offset", type=float, default=0.03, help="metres between the person and their copy")
    ap.add_argument("--salsa-step", type=int, default=10, help="every n-th SALSA frame")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    import ospace_lib
    from ospace_lib.baselines.gcff import GCFF

    detectors = {"pair detector": ospace_lib.pretrained(), "GCFF": GCFF(stride=0.7, mdl=3.0)}
    for name in args.datasets:
        frames = [f for f in ospace_lib.load_dataset(name).frames if f.annotated]
        if name == "SALSA":
            frames = frames[::args.salsa_step]
        cases = [c for c in (with_copy(f, args.offset) for f in frames) if c is not None]
        counts, merged = {}, {}
        for label, det in detectors.items():
            counts[label] = sum(any(sorted(g) == [k, len(xy) - 1] for g in det.predict(xy, yaw).groups)
                                for xy, yaw, k in cases)
            merged[label] = sum(_merged_differs(det, xy, yaw, k) for xy, yaw, k in cases)
        print(f"{name}: {len(cases)} of {len(frames)} frames have someone alone; a copy of them "
              f"{args.offset} m away makes a phantom pair in " + ", ".join(f"{v} ({k})" for k, v in counts.items())
              + "; with duplicates merged, the groups differ from the frame's own without the copy in "
              + ", ".join(f"{v} ({k})" for k, v in merged.items()), flush=True)


def _merged_differs(det, xy, yaw, k) -> bool:
    """Whether the groups with the duplicates merged differ from the detector's groups of
    the frame without the copy (the last row, a copy of row ``k``)."""
    from ospace_lib.duplicates import predict_without_duplicates

    own = det.predict(xy[:-1], yaw[:-1]).groups
    got = predict_without_duplicates(det, xy, yaw).groups
    return got != [sorted(g + [len(xy) - 1]) if k in g else g for g in own]


if __name__ == "__main__":
    main()
