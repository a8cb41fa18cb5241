"""Every annotated frame of the four datasets: the neighbourhood split gives the same groups.

GCFF with each dataset's published setting (SALSA: the one tuned on its training frames,
0.6 m / 1.0 m²) split and on the whole frame, and the committed pair detector at both T
against its committed prediction files (written by the whole-frame computation). Exits
non-zero on any difference. Takes a few minutes (SALSA: 1143 frames of 18 people).

    python benchmarks/same_groups.py
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import ospace_lib  # noqa: E402
from ospace_lib.baselines.gcff import GCFF  # noqa: E402
from ospace_lib.datasets import load_dataset  # noqa: E402
from ospace_lib.predictions import groups_for_frames, read_predictions  # noqa: E402

DATASETS = ["CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"]


def main():
    import argparse

    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    det = ospace_lib.pretrained("affinity")
    ok = True
    for name in DATASETS:
        ds = load_dataset(name)
        g = GCFF.for_dataset(ds) if ds.stride is not None else GCFF(0.6, 1.0)
        whole = GCFF(g.stride, g.mdl, split=False)
        bad = sum(not np.array_equal(g.partition(f.xy, f.yaw), whole.partition(f.xy, f.yaw)) for f in ds.frames)
        print(f"{name}: GCFF {g.stride} m / {g.mdl} m², split vs whole frame: {bad} frames differ of {len(ds)}")
        ok &= bad == 0
        slug = name.replace("/", "-")
        for T, sx in (("2/3", ""), ("1", "-T1")):
            ref = groups_for_frames(read_predictions(ROOT / f"reports/preds/beyond-affinity{sx}-seq80-{slug}.jsonl"),
                                    ds.frames)
            got = det.predict_frames(ds, T=T)
            bad = sum(sorted(a) != sorted(b) for a, b in zip(got, ref))
            print(f"{name}: pair detector T={T} vs the committed predictions: {bad} frames differ of {len(ds)}",
                  flush=True)
            ok &= bad == 0
    print("ALL SAME" if ok else "SOME DIFFER")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
