"""Which pair features carry over to a room the pair model never saw?

The trees may learn a dataset's conventions through features that tell the datasets apart
rather than the geometry of a conversation: the number of people in the frame (6 in
Cocktail Party, up to 18 in SALSA) or the distance ranks. This script trains the
put-forward recipe (every other dataset's training frames and the synthetic scenes, cut
tuned on their pooled validation frames) without some features, or with the trees held
monotone where the geometry says which way a feature must push (farther apart, or
proposals farther apart, never more likely together; together in a GCFF setting never
less likely), and scores each left-out room zero-shot: the leave-one-dataset-out mean
over the four datasets, the criterion every training variant is chosen by.

    python benchmarks/feature_transfer.py [--seeds 0 1 2] [--ensemble] [--variants NAME ...] [--json out.json]

About 30 s a variant and seed on one core. The pairs are cut from every pair's probability of the
frame (the detector's neighbourhood split leaves the partitions the same wherever no pair
of people over 6 m apart scores above the cut), so the first row is the put-forward model.

Measured on the AMD machine, zero-shot F1 T=2/3 / T=1, mean of the four datasets:

    variant                                 seed 0           seeds 1, 2         mean of the three
    every feature (put forward)             0.805 / 0.549    0.795 / 0.538, 0.796 / 0.553   0.799 / 0.547
    without n_people                        0.815 / 0.555    0.790 / 0.555, 0.793 / 0.563   0.799 / 0.558
    without absolute distance               0.812 / 0.551    0.800 / 0.545, 0.793 / 0.538   0.802 / 0.545
    without n_people and ranks              0.788 / 0.551
    every feature, monotone                 0.807 / 0.538
    without n_people and ranks, monotone    0.797 / 0.558

The trees' seed alone (early stopping's held-out pairs) moves the mean by up to 0.010 at
T=2/3 and 0.015 at T=1. Over three seeds the best variant, without the number of people,
ties at T=2/3 and gains 0.011 at T=1: not a gain at both T, so no feature is dropped.
Nor does averaging the seeds' probabilities help (``--seeds 0 1 2 3 4 --ensemble``): every
feature 0.794 / 0.537, without the number of people 0.802 / 0.554.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DECREASING = ("distance", "distance_over_nearest") + tuple(f"proposal_gap_{s}" for s in (0.5, 0.7, 0.9))


def variants(features):
    """``{name: (columns kept, monotone constraint of each kept column)}``."""
    every = list(features)
    drop = lambda *names: [f for f in every if f not in names]
    mono = lambda cols: [(-1 if f in DECREASING else 1 if f.startswith("gcff_") else 0) for f in cols]
    out = {
        "every feature (put forward)": every,
        "without n_people": drop("n_people"),
        "without n_people and ranks": drop("n_people", "rank_min", "rank_max"),
        "without absolute distance": drop("distance"),
    }
    out = {k: (v, None) for k, v in out.items()}
    out["every feature, monotone"] = (every, mono(every))
    cols = drop("n_people", "rank_min", "rank_max")
    out["without n_people and ranks, monotone"] = (cols, mono(cols))
    return out


def main():
    import numpy as np
    from sklearn.ensemble import HistGradientBoostingClassifier

    from _folds import best_cuts, lodo_scores
    from ospace_lib.beyond.affinity import FEATURES, AffinityDetector, FeatureCache, pair_targets
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="the trees' seeds (the mean is printed)")
    ap.add_argument("--ensemble", action="store_true", help="one model: the seeds' probabilities averaged")
    ap.add_argument("--variants", nargs="+", default=None, help="names of the variants to run (default all)")
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cache = FeatureCache()
    ref = AffinityDetector(seed=0)
    X_of = lambda f: ref._features(f, cache)

    rows = []
    print(f"{'variant':<40}{'LODO zero-shot mean':>22}   per dataset (T=2/3 / T=1)")
    for name, (cols, mono) in variants(FEATURES).items():
        if args.variants and name not in args.variants:
            continue
        t0 = time.time()
        idx = [FEATURES.index(c) for c in cols]

        def fit(kept):
            tr, va = B._pair_training(data, kept)
            tr = [f for f in tr if f.n_people >= 2]
            X = np.vstack([X_of(f)[:, idx] for f in tr])
            y = np.concatenate([pair_targets(f) for f in tr])
            clfs = [HistGradientBoostingClassifier(max_iter=ref.max_iter, learning_rate=ref.learning_rate,
                                                   random_state=seed, monotonic_cst=mono).fit(X, y)
                    for seed in args.seeds]
            models = []
            # one model a seed, or (--ensemble) one model whose probability is their mean
            for members in ([clfs] if args.ensemble else [[c] for c in clfs]):
                def prob(frames, members=members):
                    return [np.mean([c.predict_proba(X_of(f)[:, idx])[:, 1] for c in members], axis=0)
                            if f.n_people >= 2 else np.zeros(0) for f in frames]
                models.append((prob, best_cuts([va], [prob(va)])))
            return models

        f1 = lodo_scores(data, fit)
        mean = np.mean(list(f1.values()), axis=0)
        rows.append({"variant": name, "seeds": args.seeds, "ensemble": args.ensemble, "lodo_zero_shot": mean.tolist(), "per_dataset": f1, "seconds": time.time() - t0})
        print(f"{name:<40}{mean[0]:>13.3f} / {mean[1]:.3f}   "
              + " ".join(f"{v[0]:.3f}/{v[1]:.3f}" for v in f1.values()), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
