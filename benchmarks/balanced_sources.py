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

    from ospace_lib.beyond.affinity import THRESHOLDS, AffinityDetector, FeatureCache, _Forest, pair_targets
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.metrics import score_both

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
        for name, (tr, _) in sources.items():
            tr = [f for f in tr if f.n_people >= 2]
            Xs = np.vstack([det._features(f, cache) for f in tr])
            X.append(Xs)
            y.append(np.concatenate([pair_targets(f) for f in tr]))
            w.append(np.full(len(Xs), 1.0 / len(Xs) if weights == "balanced" else 1.0))
        X, y, w = np.vstack(X), np.concatenate(y), np.concatenate(w)
        w = w * len(w) / w.sum()
        det.classifier_ = HistGradientBoostingClassifier(max_iter=det.max_iter, learning_rate=det.learning_rate,
                                                         random_state=det.seed).fit(X, y, sample_weight=w)
        det._forest = _Forest.from_classifier(det.classifier_)
        det.calibration_ = None
        det.history = {}
        if cut == "pooled":
            det.tune([f for n in kept for f in sources[n][1]], cache)
        else:  # the best mean over the datasets of each one's validation F1
            table = {"2/3": {t: 0.0 for t in THRESHOLDS}, "1": {t: 0.0 for t in THRESHOLDS}}
            for n in kept:
                va = sources[n][1]
                groups = sweep_cuts(va, det.frame_probabilities(va, cache), THRESHOLDS)
                for t in THRESHOLDS:
                    s = score_both([f.groups for f in va], groups[t])
                    for T in table:
                        table[T][t] += s[f"T={T}"].f1 / len(kept)
            for T, sc in table.items():
                det.thresholds_[T] = float(max(sc, key=lambda t: (round(sc[t], 9), -abs(t - 0.5))))
        return det

    rows = []
    print(f"{'weights':<10}{'cut':<8}{'LODO zero-shot mean':>22}   per dataset (T=2/3 / T=1)   cuts")
    for weights, cut in (("pairs", "pooled"), ("balanced", "pooled"), ("pairs", "mean"), ("balanced", "mean")):
        t = time.time()
        f1, cuts = {}, {}
        for left, names in B.LODO.items():
            kept = [n for n in B.ALL_DATASETS if n not in names]
            det = fit(kept, weights, cut)
            cuts[left] = dict(det.thresholds_)
            for n in names:
                ds = data[n]
                probs = det.frame_probabilities(ds.frames, cache)
                f1[n] = [score_both([f.groups for f in ds.frames],
                                    det.predict_frames(ds.frames, T=T, probabilities=probs))[f"T={T}"].f1
                         for T in ("2/3", "1")]
        mean = np.mean(list(f1.values()), axis=0)
        rows.append({"weights": weights, "cut": cut, "lodo_zero_shot": mean.tolist(), "per_dataset": f1,
                     "cuts": cuts, "seconds": time.time() - t})
        print(f"{weights:<10}{cut:<8}{mean[0]:>13.3f} / {mean[1]:.3f}   "
              + " ".join(f"{v[0]:.3f}/{v[1]:.3f}" for v in f1.values()) + "   "
              + " ".join(f"{c['2/3']:.2f}/{c['1']:.2f}" for c in cuts.values()), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
