"""Does each training source counting the same help the pair model in a room it never saw?

The put-forward pair model pools every dataset's training frames and the synthetic scenes,
pair by pair, and tunes its cut on F1 over the pooled validation frames. SALSA's crowded
frames give most of those pairs (and most validation groups), so its annotators' line
weighs most in both. Here each source (each dataset's training frames, the synthetic
scenes) can carry the same total weight in the trees (``weights=balanced``) and the cut
can be the one with the best *mean over the datasets* of their validation F1
(``cut=mean``), so that no room's convention dominates. Chosen, as every training variant
is, by the leave-one-dataset-out zero-shot mean over the four datasets (Coffee Break's
two sequences left out together); no test frame chooses anything.

    python benchmarks/balanced_sources.py [--json out.json]

About a minute for the four variants on one core. Measured on the AMD machine
(zero-shot F1 T=2/3 / T=1, mean of the four datasets):

    weights   cut       LODO mean        Cocktail Party  Seq1         Seq2         SALSA
    pairs     pooled    0.805 / 0.549    0.763/0.394     0.682/0.403  0.926/0.706  0.850/0.690   (put forward)
    balanced  pooled    0.795 / 0.543    0.717/0.352     0.694/0.409  0.918/0.726  0.851/0.684
    pairs     mean      0.824 / 0.527    0.839/0.307     0.682/0.403  0.926/0.706  0.850/0.690
    balanced  mean      0.795 / 0.519    0.717/0.257     0.694/0.409  0.918/0.726  0.851/0.684

No variant is above the put-forward recipe at both T. With Cocktail Party left out, the
mean-of-datasets rule moves its cuts from 0.40 / 0.50 to 0.20 / 0.70, which lifts Cocktail
Party at T=2/3 and costs it at T=1; equal weights cost Cocktail Party at both. Not put
forward.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main():
    import numpy as np
    from sklearn.ensemble import HistGradientBoostingClassifier

    from _folds import best_cuts, lodo_scores
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache, pair_targets
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cache = FeatureCache()

    def fit(kept, weights, cut):
        sources = {n: B._pooled(data, (n,)) for n in kept}
        sources["scenes"] = (B._scenes(), [])
        det = AffinityDetector(seed=0)
        X, y, w = [], [], []
        for tr, _ in sources.values():
            tr = [f for f in tr if f.n_people >= 2]
            Xs = np.vstack([det._features(f, cache) for f in tr])
            X.append(Xs)
            y.append(np.concatenate([pair_targets(f) for f in tr]))
            w.append(np.full(len(Xs), 1.0 / len(Xs) if weights == "balanced" else 1.0))
        X, y, w = np.vstack(X), np.concatenate(y), np.concatenate(w)
        clf = HistGradientBoostingClassifier(max_iter=det.max_iter, learning_rate=det.learning_rate,
                                             random_state=det.seed).fit(X, y, sample_weight=w * len(w) / w.sum())

        def prob(frames):
            return [clf.predict_proba(det._features(f, cache))[:, 1] if f.n_people >= 2 else np.zeros(0)
                    for f in frames]

        va = [sources[n][1] for n in kept]
        return [(prob, best_cuts(va, [prob(v) for v in va], mean_of_sets=cut == "mean"))]

    rows = []
    print(f"{'weights':<10}{'cut':<8}{'LODO zero-shot mean':>22}   per dataset (T=2/3 / T=1)   cuts")
    for weights, cut in (("pairs", "pooled"), ("balanced", "pooled"), ("pairs", "mean"), ("balanced", "mean")):
        t = time.time()
        cuts = []   # each left-out room's cuts, in LODO's order

        def fit_keeping_cuts(kept):
            models = fit(kept, weights, cut)
            cuts.append(models[0][1])
            return models

        f1 = lodo_scores(data, fit_keeping_cuts)
        mean = np.mean(list(f1.values()), axis=0)
        rows.append({"weights": weights, "cut": cut, "lodo_zero_shot": mean.tolist(), "per_dataset": f1,
                     "cuts": cuts, "seconds": time.time() - t})
        print(f"{weights:<10}{cut:<8}{mean[0]:>13.3f} / {mean[1]:.3f}   "
              + " ".join(f"{v[0]:.3f}/{v[1]:.3f}" for v in f1.values()) + "   "
              + " ".join(f"{c['2/3']:.2f}/{c['1']:.2f}" for c in cuts), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
