"""Time GCFF per frame on one core; fail if Cocktail Party's median exceeds 5 ms.

Usage: ``python benchmarks/bench_gcff.py`` (datasets from ``$OSPACE_DATA``, else
``../shared/datasets`` beside the checkout when it exists).

Every annotated frame of each dataset is timed (``GCFF.predict_frame``, after one
warm-up pass). Datasets without published GCFF parameters (SALSA) are timed with
Cocktail Party's (stride 0.7 m, mdl 3 m²); their timings say so.
"""

import os

# one thread everywhere, before numpy (or torch) is imported
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
_shared = ROOT.parent / "shared" / "datasets"
if not os.environ.get("OSPACE_DATA") and _shared.is_dir():
    os.environ["OSPACE_DATA"] = str(_shared)

import numpy as np  # noqa: E402

from ospace_lib.baselines.gcff import GCFF  # noqa: E402
from ospace_lib.datasets import DatasetError, load_dataset  # noqa: E402
from ospace_lib.metrics import score_both  # noqa: E402
from _timing import loops_line  # noqa: E402

if "torch" in sys.modules:  # not needed by GCFF; if something imported it, one thread too
    sys.modules["torch"].set_num_threads(1)

BUDGET_MS = 5.0
DATASETS = ["CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"]


def time_frames(model, frames, repeats=3):
    """Per-frame times in ms: the best of ``repeats`` runs of each frame."""
    for f in frames:  # warm-up
        model.partition(f.xy, f.yaw)
    out = np.empty(len(frames))
    for k, f in enumerate(frames):
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            model.partition(f.xy, f.yaw)
            best = min(best, time.perf_counter() - t0)
        out[k] = best * 1e3
    return out


def main() -> int:
    import argparse

    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    try:
        cocktail = load_dataset("CocktailParty")
    except DatasetError as e:
        print(f"bench_gcff: cannot run: {e}", file=sys.stderr)
        return 2
    fallback = GCFF.for_dataset(cocktail)
    cp_median = None
    print(loops_line())
    print(f"{'dataset':18s} {'frames':>6s} {'people':>6s} {'median ms':>9s} {'p90 ms':>7s}  F1 T=2/3 / T=1   parameters")
    for name in DATASETS:
        try:
            d = cocktail if name == "CocktailParty" else load_dataset(name)
        except DatasetError as e:
            print(f"{name:18s} skipped: {e}")
            continue
        if d.stride is not None and d.mdl is not None:
            model, note = GCFF.for_dataset(d), "published"
        else:
            model, note = fallback, "Cocktail Party's (none published)"
        ms = time_frames(model, d.frames)
        sc = score_both([f.groups for f in d.frames], model.predict_frames(d))
        people = max(f.n_people for f in d.frames)
        print(f"{name:18s} {len(d):6d} {people:6d} {np.median(ms):9.3f} {np.percentile(ms, 90):7.3f}"
              f"  {sc['T=2/3'].f1:.3f} / {sc['T=1'].f1:.3f}    {note}: stride {model.stride:g} m, mdl {model.mdl:g} m²")
        if name == "CocktailParty":
            cp_median = float(np.median(ms))
    ok = cp_median is not None and cp_median <= BUDGET_MS
    print(f"Cocktail Party median {cp_median:.3f} ms per frame: {'OK' if ok else 'FAIL'} (budget {BUDGET_MS} ms)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
