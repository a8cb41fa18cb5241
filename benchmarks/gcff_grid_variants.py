"""The pair model's GCFF grid: which settings' co-memberships are worth their time.

Most of the pair detector's time in a crowd is GCFF run at the settings of
:data:`~ospace_lib.beyond.affinity.GCFF_GRID` (now six: strides 0.5 / 0.7 / 0.9 m, label
costs 1 / 3 m²; ``no6`` below). The earlier grid had nine, with 6 m² costs too, and
those cost most: they join a dense crowd into one large neighbourhood. ``wide8`` adds
strides of 1.1 m, for o-spaces wider than the 0.9 m stride reaches. This trains the
put-forward recipe (every dataset's training frames and the synthetic scenes) with each
grid and scores each the way the model is chosen, never on test frames:

* ``lodo``: leave one dataset out, zero-shot F1 on every frame of the room left out,
  mean of the four datasets (Coffee Break's two sequences left out together);
* ``cv5 val``: Cocktail Party's five sequential folds (our protocol), mean F1 on each
  fold's validation block;
* ``seq80 val``: the validation parts of the four datasets, mean;

and reports beside them, not used to choose: the five folds' test blocks, Cocktail
Party's paper test frames, and the seq80 model's CPU ms per frame for 50 people 2.5 m
apart (one core, median of 5 seeded crowds, best of 3 runs each).

    python benchmarks/gcff_grid_variants.py [--variants all9,no6,...] [--json out.json]

About six minutes a variant on the 2-core CPU.
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

STRIDES = (0.5, 0.7, 0.9)
VARIANTS = {
    "all9": tuple((s, m) for s in STRIDES for m in (1.0, 3.0, 6.0)),   # the earlier grid
    "no6": tuple((s, m) for s in STRIDES for m in (1.0, 3.0)),          # the committed grid: no 6 m² settings
    "mdl123": tuple((s, m) for s in STRIDES for m in (1.0, 2.0, 3.0)),  # nine settings, smaller costs
    "mdl3": tuple((s, 3.0) for s in STRIDES),                           # Cocktail Party's cost alone
    "wide8": tuple((s, m) for s in STRIDES + (1.1,) for m in (1.0, 3.0)),  # the committed grid + 1.1 m strides
}


def crowd_ms(det, people=50, spacing=2.5, scenes=5, repeats=3):
    """Median CPU ms per frame of ``det`` on seeded crowds (one core)."""
    import statistics

    from ospace_lib.neighbourhoods import synthetic_crowd

    frames = [synthetic_crowd(people, spacing=spacing, seed=s)[:2] for s in range(scenes)]
    det.predict(*frames[0])
    ms = []
    for xy, yaw in frames:
        best = float("inf")
        for _ in range(repeats):
            t = time.thread_time()
            det.predict(xy, yaw)
            best = min(best, time.thread_time() - t)
        ms.append(best * 1e3)
    return statistics.median(ms)


def main():
    import numpy as np

    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cp = data["CocktailParty"]
    cache = FeatureCache()

    def f1(det, frames):
        frames = list(frames)
        probs = det.frame_probabilities(frames, cache)
        truth = [f.groups for f in frames]
        return [score_both(truth, det.predict_frames(frames, T=T, probabilities=probs))[f"T={T}"].f1
                for T in ("2/3", "1")]

    rows = []
    head = f"{'variant':<8}{'lodo':>14}{'cv5 val':>14}{'seq80 val':>14}{'cv5 test':>14}{'cp test':>14}{'ms@50':>7}{'s':>5}"
    print(head, flush=True)
    for name in args.variants.split(","):
        grid = VARIANTS[name]
        t = time.time()
        kw = {"gcff_grid": grid, "seed": 0}
        lodo = []
        for left, names in B.LODO.items():
            kept = [n for n in B.ALL_DATASETS if n not in names]
            det = AffinityDetector(**kw).fit(*B._pair_training(data, kept), cache=cache)
            lodo += [f1(det, data[n].frames) for n in names]
        cv_val, cv_test = [], []
        for k in range(1, 6):
            split = f"cv5-fold{k}"
            det = AffinityDetector(**kw).fit(*B._pair_training(data, cp_split=split), cache=cache)
            p = split_parts(len(cp), split)
            cv_val.append(f1(det, part_frames(cp, p["val"])))
            cv_test.append(f1(det, part_frames(cp, p["test"])))
        det = AffinityDetector(**kw).fit(*B._pair_training(data), cache=cache)
        seq_val = []
        for n in B.ALL_DATASETS:
            q = split_parts(len(data[n]), "seq80")
            seq_val.append(f1(det, part_frames(data[n], q["val"])))
        cp_test = f1(det, part_frames(cp, split_parts(len(cp), "seq80")["test"]))
        ms = crowd_ms(det)
        r = {"variant": name, "grid": grid, "lodo": np.mean(lodo, 0).tolist(), "cv5_val": np.mean(cv_val, 0).tolist(),
             "seq80_val": np.mean(seq_val, 0).tolist(), "cv5_test": np.mean(cv_test, 0).tolist(),
             "cp_test": cp_test, "ms_at_50": ms, "per_dataset_lodo": lodo, "seconds": time.time() - t}
        rows.append(r)
        cell = lambda v: f"{v[0]:.3f}/{v[1]:.3f}"  # noqa: E731
        print(f"{name:<8}{cell(r['lodo']):>14}{cell(r['cv5_val']):>14}{cell(r['seq80_val']):>14}"
              f"{cell(r['cv5_test']):>14}{cell(r['cp_test']):>14}{ms:>7.1f}{r['seconds']:>5.0f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.exit(main())
