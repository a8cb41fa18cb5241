"""A model search for the trees as DANTE's authors ran one for DANTE, on their folds and file.

DANTE's authors kept, for each fold, the best of many runs by validation F1 at T=1 (the
validation frames sandwich the test block under their protocol, ``cv5-dante``). Could
the same search lift the put-forward pair detector? For each fold (Cocktail Party read
from ``--file``, the DS_utils text file by default) this trains the candidates:

* the put-forward recipe (every dataset's training frames and the 200 synthetic scenes)
  with seeds 0 to 4;
* the same without the synthetic scenes; on Cocktail Party alone (no other dataset, no
  scenes); without GCFF's co-memberships (``gcff_grid=()``); with slower boosting (400
  rounds at a learning rate of 0.05);

each with its cuts tuned as ``reproduce`` tunes them (the pooled validation frames of
every dataset and the fold). Printed, means of the five folds (F1 T=2/3 / T=1):

* each candidate on the fold's Cocktail Party validation frames and test block, each T on
  its own cut and, as DANTE's authors score, both T on the T=1 cut (one detection);
* the spread over the five seeds, and the five seeds' probabilities averaged (one cut of
  each T tuned on the pooled validation frames of the average);
* **the search**: for each fold the candidate with the best validation F1 at T=1 (ties:
  the better one-detection F1 at T=2/3, then the order above), scored on the test block.

    python benchmarks/fold_model_search.py [--file dsutils/CocktailParty] [--json out.json]

Not a test: about five minutes on the 2-core CPU (50 trainings, the pair features
computed once a grid).
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from _folds import cut_scores, fold_arguments, fold_data  # noqa: E402

SEEDS = (0, 1, 2, 3, 4)


def candidates(B) -> dict:
    """``{label: (AffinityDetector keywords, training datasets, synthetic scenes)}``."""
    out = {f"put forward, seed {s}": ({"seed": s}, B.ALL_DATASETS, B.SYNTHETIC_SCENES) for s in SEEDS}
    out["no synthetic scenes"] = ({}, B.ALL_DATASETS, 0)
    out["Cocktail Party alone"] = ({}, ("CocktailParty",), 0)
    out["no GCFF co-memberships"] = ({"gcff_grid": ()}, B.ALL_DATASETS, B.SYNTHETIC_SCENES)
    out["slower boosting"] = ({"max_iter": 400, "learning_rate": 0.05}, B.ALL_DATASETS, B.SYNTHETIC_SCENES)
    return out


def main():
    from ospace_lib.beyond.adapt import _pick, sweep_cuts
    from ospace_lib.beyond.affinity import THRESHOLDS, AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    args = fold_arguments(B.DSUTILS_CP)
    data, ds, with_file = fold_data(args.file)
    caches = {}   # one feature cache a GCFF grid
    cands = candidates(B)

    def both(frames, groups):
        s = score_both([f.groups for f in frames], groups)
        return s["T=2/3"].f1, s["T=1"].f1

    res = {}          # (fold, label) -> (validation, test)
    averaged = []
    for k in range(1, 6):
        split = f"cv5-dante-fold{k}"
        p = split_parts(len(ds), split)
        val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
        seed_probs = []
        for label, (kw, names, scenes) in cands.items():
            det = AffinityDetector(**kw)
            cache = caches.setdefault(det.gcff_grid, FeatureCache())
            tr, va = B._pair_training(with_file, names=names, cp_split=split, scenes=scenes)
            det.fit(tr, va, cache=cache)
            cut = (det.thresholds_["2/3"], det.thresholds_["1"])
            pv, pt = det.frame_probabilities(val, cache), det.frame_probabilities(test, cache)
            res[(k, label)] = (cut_scores(val, pv, *cut), cut_scores(test, pt, *cut))
            if label.startswith("put forward"):
                seed_probs.append((det.frame_probabilities(va, cache), pt))
        # the five seeds' probabilities averaged, the cuts tuned on the pooled validation frames
        pool = [np.mean(z, axis=0) for z in zip(*(a for a, _ in seed_probs))]
        mean_test = [np.mean(z, axis=0) for z in zip(*(b for _, b in seed_probs))]
        table = {t: dict(zip(("2/3", "1"), both(va, g))) for t, g in sweep_cuts(va, pool, THRESHOLDS).items()}
        cut = [_pick(table, T, 0.5) for T in ("2/3", "1")]   # AffinityDetector.tune's rule: ties nearest 0.5
        averaged.append(cut_scores(test, mean_test, *cut))
        print(f"fold {k} done", file=sys.stderr, flush=True)

    def mean(rows):
        return np.mean(rows, axis=0)

    fmt = lambda m: f"{m[0]:.3f} / {m[1]:.3f} | {m[2]:.3f} / {m[1]:.3f}"  # noqa: E731
    print(f"\n{args.file}, DANTE's protocol; mean of five folds, F1 T=2/3 / T=1 (each T on its own cut | "
          "one detection: both T on the T=1 cut)\n")
    print("| candidate | validation | validation, one detection | test | test, one detection |")
    print("|---|---|---|---|---|")
    out = {"candidates": {}}
    for label in cands:
        v, t = mean([res[(k, label)][0] for k in range(1, 6)]), mean([res[(k, label)][1] for k in range(1, 6)])
        out["candidates"][label] = {"validation": v.tolist(), "test": t.tolist()}
        print(f"| {label} | {fmt(v)} | {fmt(t)} |")
    seeds = [mean([res[(k, f"put forward, seed {s}")][1] for k in range(1, 6)]) for s in SEEDS]
    lo, hi = np.min(seeds, axis=0), np.max(seeds, axis=0)
    a = mean(averaged)
    picked = [max(cands, key=lambda c: (round(res[(k, c)][0][1], 9), round(res[(k, c)][0][2], 9),
                                        -list(cands).index(c))) for k in range(1, 6)]
    s = mean([res[(k, c)][1] for k, c in zip(range(1, 6), picked)])
    out.update({"seed_range_test": [lo.tolist(), hi.tolist()], "seed_mean_test": mean(seeds).tolist(),
                "seeds_averaged_test": a.tolist(), "search": {"picked": picked, "test": s.tolist()}})
    print(f"\nfive seeds, test: T=2/3 {lo[0]:.3f}-{hi[0]:.3f} (one detection {lo[2]:.3f}-{hi[2]:.3f}), "
          f"T=1 {lo[1]:.3f}-{hi[1]:.3f}; their mean {fmt(mean(seeds))}")
    print(f"the five seeds' probabilities averaged, test: {fmt(a)}")
    print(f"the search (each fold's best validation F1 at T=1): {', '.join(picked)}")
    print(f"  test: {fmt(s)}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
