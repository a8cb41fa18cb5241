"""A causal-temporal pair model on Cocktail Party's dense tracks, against the single-frame one.

Cocktail Party's tracks run at 15 Hz (25,052 frames); every 75th frame is annotated. A
causal model may look at the seconds *before* an annotated frame. This script adds, to
each pair's single-frame features, what the pair did over the past ``W`` seconds (every
5th tracked frame): how often GCFF put the two together at each setting of the pair features' grid,
their mean distance, mean mutual facing, the share of frames they stood within 2 m, and
the share of frames both were tracked. The trees are trained as the put-forward detector
is (the training parts of every dataset; the other datasets have no dense tracks, so their
temporal features are marked missing with -1) and the cut is tuned on the validation
parts, fold by fold (``cv5``). The model is selected by validation F1 only; test F1 is
printed beside it.

    python benchmarks/causal_temporal.py [--seconds 3 10]

Measured on the 2-core CPU with the earlier nine-setting grid (about 7 minutes, other jobs
running), F1 T=2/3 / T=1, fold means:
single frame 0.875 / 0.692 (validation), 0.851 / 0.659 (test); past 3 s 0.876 / 0.702, 0.823 / 0.638;
past 10 s 0.890 / 0.712, 0.829 / 0.623. Validation rises, test falls (fold 3: 0.802 -> 0.642 at
T=2/3, where the cut tuned on validation moves): not put forward.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def temporal_features(dense, index, frame, W: int, step: int, models) -> np.ndarray:
    """Past-window features (pairs x 14) of one annotated ``frame`` at dense position ``index``."""
    P = frame.n_people
    i, j = np.triu_indices(P, 1)
    n = len(i)
    together = np.zeros((n, len(models)))
    both, dist, face, near = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    steps = range(max(0, index - W), index, step)
    for k in steps:
        g = dense.frames[k]
        if g.n_people < 2:
            continue
        labs = np.array([m.partition(g.xy, g.yaw, validate=False) for m in models])
        loc = {int(x): m for m, x in enumerate(g.ids)}
        a = np.array([loc.get(int(frame.ids[p]), -1) for p in i])
        b = np.array([loc.get(int(frame.ids[p]), -1) for p in j])
        ok = (a >= 0) & (b >= 0)
        if not ok.any():
            continue
        aa, bb = a[ok], b[ok]
        both[ok] += 1
        together[ok] += (labs[:, aa] == labs[:, bb]).T
        d = g.xy[bb] - g.xy[aa]
        r = np.linalg.norm(d, axis=1) + 1e-9
        bearing = np.arctan2(d[:, 1], d[:, 0])
        dist[ok] += r
        face[ok] += np.cos(bearing - g.yaw[aa]) + np.cos(bearing + np.pi - g.yaw[bb])
        near[ok] += r < 2.0
    m = np.maximum(both, 1)
    out = np.c_[together / m[:, None], together.mean(1) / m, dist / m, face / m, near / m, both / max(1, len(steps))]
    out[both == 0] = -1.0
    return out


def main() -> int:
    from sklearn.ensemble import HistGradientBoostingClassifier

    from ospace_lib.beyond.affinity import GCFF_GRID, THRESHOLDS, _gcff_models, average_link, pair_features, pair_targets
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments.beyond import ALL_DATASETS, _pooled
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, nargs="+", default=[3.0, 10.0])
    args = ap.parse_args()
    t0 = time.time()
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    cp = data["CocktailParty"]
    dense = load_dataset("CocktailParty", annotated_only=False)
    at = {f.timestamp: k for k, f in enumerate(dense.frames)}
    cp_no = {id(f): n for n, f in enumerate(cp.frames)}
    models = _gcff_models(tuple(GCFF_GRID), 10)
    static = {}
    width = 14

    def feats(f, W):
        if id(f) not in static:
            static[id(f)] = pair_features(f.xy, f.yaw)[0]
        s = static[id(f)]
        if W == 0:
            return s
        if id(f) in cp_no:
            key = (cp_no[id(f)], W)
            if key not in static:
                static[key] = temporal_features(dense, at[f.timestamp], f, W, 5, models)
            x = static[key]
        else:
            x = -np.ones((len(s), width))
        return np.c_[s, x] if len(s) else np.zeros((0, s.shape[1] + width))

    print(f"{'model':<30}{'CP val T=2/3':>13}{'T=1':>7}{'test T=2/3':>12}{'T=1':>7}   test per fold")
    for W in [0] + [int(round(15 * s)) for s in args.seconds]:
        rows = []
        for k in range(1, 6):
            split = f"cv5-fold{k}"
            tr, va = _pooled(data, cp_split=split)
            tr = [f for f in tr if f.n_people >= 2]
            X = np.vstack([feats(f, W) for f in tr])
            y = np.concatenate([pair_targets(f) for f in tr])
            clf = HistGradientBoostingClassifier(max_iter=200, learning_rate=0.1, random_state=0).fit(X, y)
            parts = split_parts(len(cp), split)
            te, cpva = list(cp.frames[parts["test"]]), list(cp.frames[parts["val"]])
            prob = {id(f): clf.predict_proba(feats(f, W))[:, 1] if f.n_people >= 2 else np.zeros(0) for f in va + te}

            def cut(frames, thr):
                return [labels_to_groups(f.ids, average_link(f.n_people, prob[id(f)], thr)) for f in frames]

            row = []
            for T in ("2/3", "1"):
                sc = {t: score_both([f.groups for f in va], cut(va, t))[f"T={T}"].f1 for t in THRESHOLDS}
                thr = max(sc, key=lambda t: (round(sc[t], 9), -abs(t - 0.5)))
                row += [score_both([f.groups for f in cpva], cut(cpva, thr))[f"T={T}"].f1,
                        score_both([f.groups for f in te], cut(te, thr))[f"T={T}"].f1]
            rows.append(row)
        r = np.mean(rows, axis=0)
        name = "single frame (put forward)" if W == 0 else f"causal-temporal, past {W / 15:g} s"
        print(f"{name:<30}{r[0]:>13.3f}{r[2]:>7.3f}{r[1]:>12.3f}{r[3]:>7.3f}   "
              + " ".join(f"{x[1]:.3f}/{x[3]:.3f}" for x in rows), flush=True)
    print(f"({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
