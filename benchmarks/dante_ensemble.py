"""DANTE combined with the pair trees under DANTE's protocol: one affinity, both networks.

For each of Cocktail Party's five folds under DANTE's protocol (``cv5-dante``: validation
the frames on each side of the test block), DANTE (ours, default hyper-parameters) and
the put-forward pair detector are trained on the fold's training frames (the pair
detector with the other datasets and the synthetic scenes, as ``make reproduce`` trains
it). Each pair's affinity is then ``w * p_trees + (1 - w) * p_dante``, and the groups are
DANTE's: dominant sets, kept when their cohesion reaches a threshold. ``w`` (0, 0.25,
0.5, 0.75, 1) and the cohesion threshold (DANTE's grid) are chosen per fold and per T by
F1 on the validation frames; the test block scores the choice. Printed beside it, on
the same test frames: each detector alone, and ``w = 0.5`` with its own threshold.

    python benchmarks/dante_ensemble.py [--file CocktailParty | dsutils/CocktailParty] [--json out.json]

Not a test: about eight minutes a file on the 2-core CPU.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)


def main():
    import numpy as np

    from ospace_lib import load_dataset
    from ospace_lib.baselines.dante import THRESHOLDS, DanteDetector, dominant_sets, groups_from_sets
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="CocktailParty", help="CocktailParty (the .mat) or dsutils/CocktailParty")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    ds = load_dataset(args.file)
    data["CocktailParty"] = ds  # the pair detector trains on the same file as DANTE
    cache = FeatureCache()
    res = []
    for k in range(1, 6):
        t = time.time()
        split = f"cv5-dante-fold{k}"
        p = split_parts(len(ds), split)
        val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
        dante = DanteDetector(seed=0).fit(part_frames(ds, p["train"]), val)
        trees = AffinityDetector(seed=0).fit(*B._pair_training(data, cp_split=split), cache=cache)

        def pairs(frames):
            out = []
            for f in frames:
                i, j = np.triu_indices(f.n_people, 1)
                if f.n_people < 2:
                    out.append((np.zeros(0), np.zeros(0)))
                    continue
                out.append((trees.predict(f.xy, f.yaw).extras["affinity"][i, j], dante.affinity(f.xy, f.yaw)[i, j]))
            return out

        sets = {}

        def groups(frames, pp, w, thr, tag):
            got = []
            for q, (f, (a, b)) in enumerate(zip(frames, pp)):
                key = (tag, q, w)
                if key not in sets:
                    A = np.zeros((f.n_people, f.n_people))
                    i, j = np.triu_indices(f.n_people, 1)
                    A[i, j] = A[j, i] = w * a + (1 - w) * b
                    sets[key] = dominant_sets(A) if f.n_people >= 2 else []
                lab = np.arange(f.n_people) + f.n_people  # alone unless in a kept set
                for g, m in enumerate(groups_from_sets(sets[key], thr)):
                    lab[list(m)] = g
                got.append(labels_to_groups(f.ids, lab))
            return got

        pv, pt = pairs(val), pairs(test)
        tv, tt = [f.groups for f in val], [f.groups for f in test]
        fold = {"fold": k}
        for T in ("2/3", "1"):
            key = f"T={T}"
            scored = {(w, c): score_both(tv, groups(val, pv, w, c, "val"))[key].f1 for w in WEIGHTS for c in THRESHOLDS}
            w, c = max(scored, key=lambda wc: (round(scored[wc], 9), -abs(wc[0] - 0.5)))
            half = max(THRESHOLDS, key=lambda c_: round(scored[(0.5, c_)], 9))
            fold[T] = {"w": w, "threshold": c, "val": scored[(w, c)],
                       "test": score_both(tt, groups(test, pt, w, c, "test"))[key].f1,
                       "test_half": score_both(tt, groups(test, pt, 0.5, half, "test"))[key].f1,
                       "test_trees": score_both(tt, trees.predict_frames(test, T=T))[key].f1,
                       "test_dante": score_both(tt, dante.predict_frames(test, T=T))[key].f1}
        res.append(fold)
        print(f"fold {k} ({time.time() - t:.0f} s): " + "; ".join(
            f"T={T} w={fold[T]['w']:g} -> {fold[T]['test']:.3f} (trees {fold[T]['test_trees']:.3f}, "
            f"DANTE {fold[T]['test_dante']:.3f})" for T in ("2/3", "1")), flush=True)
    cols = ("val", "test", "test_half", "test_trees", "test_dante")
    mean = {T: {m: float(np.mean([r[T][m] for r in res])) for m in cols} for T in ("2/3", "1")}
    print(f"\n{args.file}, DANTE's protocol, mean of five folds (F1 T=2/3 / T=1):")
    for m, label in zip(cols, ("ensemble, validation", "ensemble (w and threshold chosen on validation)",
                               "w = 0.5", "pair trees alone", "DANTE alone")):
        print(f"  {label:<50}{mean['2/3'][m]:.3f} / {mean['1'][m]:.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"file": args.file, "folds": res, "mean": mean}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
