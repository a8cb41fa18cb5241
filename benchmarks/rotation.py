"""How much the groups depend on which way the floor's axes point.

Every annotated frame of each dataset is turned about the origin, positions and
orientations together, by a few angles; the script counts the frames whose groups
differ from the unturned frame's, and the F1 (T=2/3 / T=1) over all the dataset's frames,
for GCFF (Cocktail Party's setting), the committed pair detector
(``ospace_lib.pretrained()``) and the scene-centred heatmap detector
(``pretrained("anyroom")``, whose orientation buckets are fixed to the floor's axes).

GCFF and the pair features are functions of distances and angle differences, so a turn
changes them only by rounding (about 1e-16). That is enough to move the pair detector on
frames whose orientations are quantised, as Coffee Break's are (quarter turns): the cosine
of two people's right angle is 6e-17 in the file and a few times 1e-16 once turned, and the
trees learned splits between such values (relative_orientation has 16 split thresholds
under 1e-9 in magnitude, facing_sum 3). On frames with continuous orientations (Cocktail
Party) nothing moves. Measure the thresholds with ``--thresholds``.

Not a test: two to three minutes on the 2-core CPU.

    python benchmarks/rotation.py [--datasets CocktailParty ...] [--angles 0.3 1.5708] [--json out.json]
"""

import argparse
import json
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

DATASETS = ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA")
ANGLES = (0.3, np.pi / 2, 2.0, np.pi)


def turned(frame, angle: float):
    """``frame`` turned by ``angle`` radians about the origin (positions and orientations)."""
    c, s = np.cos(angle), np.sin(angle)
    xy = frame.xy @ np.array([[c, s], [-s, c]])
    return frame.replace(xy=xy, yaw=frame.yaw + angle)


def measure(det, frames, angles) -> dict:
    """Frames changed and F1 for each angle (groups compared as sets of ids)."""
    from _invariance import changed_and_f1

    return changed_and_f1(det, frames, {f"{a:.4g}": (lambda f, a=a: turned(f, a)) for a in angles})


def tiny_thresholds(det, below: float = 1e-9) -> dict:
    """For each pair feature, how many of the trees' split thresholds are under ``below`` in magnitude."""
    forest = det._forest
    split = np.isfinite(forest.threshold)
    out = {}
    for c, name in enumerate(det.feature_names):
        th = forest.threshold[split & (forest.feature == c)]
        if np.any(np.abs(th) < below):
            out[name] = {"splits": int(len(th)), "under": int(np.sum(np.abs(th) < below))}
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--datasets", nargs="+", default=list(DATASETS))
    p.add_argument("--angles", nargs="+", type=float, default=list(ANGLES))
    p.add_argument("--thresholds", action="store_true", help="only count the trees' split thresholds under 1e-9")
    p.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    import ospace_lib
    from _invariance import print_row
    from ospace_lib.baselines.gcff import GCFF

    pair = ospace_lib.pretrained()
    if args.thresholds:
        print(json.dumps(tiny_thresholds(pair)))
        return
    detectors = [("GCFF (Cocktail Party's setting)", GCFF(stride=0.7, mdl=3.0)), ("pair detector", pair),
                 ("anyroom heatmap", ospace_lib.pretrained("anyroom"))]
    result = {}
    for name in args.datasets:
        ds = ospace_lib.load_dataset(name)
        frames = [f for f in ds.frames if f.annotated]
        result[name] = {"frames": len(frames)}
        for label, det in detectors:
            result[name][label] = measure(det, frames, args.angles)
            print_row(name, len(frames), label, result[name][label])
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
