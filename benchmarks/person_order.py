"""How much the groups depend on the order in which a frame lists its people.

GCFF's graph cut (alpha-expansion) visits the candidate o-spaces in the order of the
people who propose them, so the same frame listed in another order can come out as
another partition; the pair detector reads GCFF's partitions as features, so it inherits
this. DANTE's network and the heatmap detectors see the people as a set.

For every annotated frame of each dataset, the people are listed in reverse and in three
seeded shuffles; the script counts the frames whose groups differ from those of the file's
order, and the F1 (T=2/3 / T=1) of each order over all the dataset's frames: GCFF at its
published setting for the dataset (SALSA, which has none: Cocktail Party's), and the
committed pair detector (``ospace_lib.pretrained()``, whose training parts these frames
include: this measures the order, not the detector).
``GroupTracker`` hands the detector each frame's people sorted by id, so a robot's tracker
output does not depend on the order its perception lists them.

Not a test: about two minutes on the 2-core CPU.

    python benchmarks/person_order.py [--datasets CocktailParty ...] [--json out.json]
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
SEEDS = (0, 1, 2)


def orders(n: int) -> dict:
    """The orders tried for a frame of ``n`` people: reversed and seeded shuffles."""
    out = {"reversed": np.arange(n)[::-1]}
    for s in SEEDS:
        out[f"shuffle {s}"] = np.random.default_rng([s, n]).permutation(n)
    return out


def reordered(name: str):
    """The frame with its people listed in the order ``name`` of :func:`orders`."""
    def change(f):
        perm = orders(f.n_people)[name]
        return f.replace(ids=f.ids[perm], xy=f.xy[perm], yaw=f.yaw[perm])
    return change


def measure(det, frames) -> dict:
    """Frames changed and F1 for each order (groups compared as sets of ids)."""
    from _invariance import changed_and_f1

    return changed_and_f1(det, frames, {name: reordered(name) for name in orders(2)})


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--datasets", nargs="+", default=list(DATASETS))
    p.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    import ospace_lib
    from _invariance import print_row
    from ospace_lib.baselines.gcff import GCFF

    pair = ospace_lib.pretrained()
    result = {}
    for name in args.datasets:
        ds = ospace_lib.load_dataset(name)
        frames = [f for f in ds.frames if f.annotated]
        result[name] = {"frames": len(frames)}
        try:
            gcff = ("GCFF (published setting)", GCFF.for_dataset(ds))
        except ValueError:      # SALSA has none: Cocktail Party's
            gcff = ("GCFF (Cocktail Party's setting)", GCFF(stride=0.7, mdl=3.0))
        for label, det in (gcff, ("pair detector", pair)):
            result[name][label] = measure(det, frames)
            print_row(name, len(frames), label, result[name][label])
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
