"""A causal-temporal pair model on Cocktail Party's dense tracks, against the single-frame one.

Cocktail Party's tracks run at 15 Hz (25,052 frames); every 75th frame is annotated. A
causal model may look at the seconds *before* an annotated frame. This script adds, to
each pair's single-frame features, what the pair did over the past ``W`` seconds (every
5th tracked frame): how often GCFF put the two together at each setting of the pair
features' grid, their mean distance, mean mutual facing, the share of frames they stood
within 2 m, and the share of frames both were tracked. The trees are trained as the
put-forward detector is (the training parts of every dataset, with ``--scenes 200`` its
synthetic scenes too; the other datasets and the scenes have no dense tracks, so their
temporal features are marked missing with -1) and each T's cut is tuned on the validation
parts, fold by fold. The model is selected by validation F1 only; test F1 is printed
beside it, and "one cut" is T=2/3 scored on the T=1 cut (one detection, as DANTE's authors
score). With ``--file dsutils/CocktailParty`` the annotated frames come from DANTE's file
and the past from the ``.mat``'s tracks (its people matched to the tracks' ids, checked by
position wherever both files hold everyone).

    python benchmarks/causal_temporal.py [--seconds 3 10] [--protocol cv5|cv5-dante]
                                         [--file CocktailParty|dsutils/CocktailParty] [--scenes N]

About 2 to 3 minutes a run on one core of the AMD machine (six-setting grid). F1 T=2/3 /
T=1, fold means, Cocktail Party's validation frames then test:

    file, protocol, training        single frame               past 3 s                   past 10 s
    .mat, ours                      0.872/0.690  0.854/0.610   0.872/0.691  0.856/0.651   0.878/0.715  0.851/0.634
    .mat, ours, + 200 scenes        0.879/0.695  0.830/0.610   0.872/0.691  0.830/0.663   0.871/0.711  0.843/0.645
    .mat, DANTE's                   0.852/0.649  0.857/0.609   0.854/0.657  0.860/0.656   0.852/0.659  0.864/0.669
    .mat, DANTE's, + 200 scenes     0.853/0.656  0.855/0.603   0.845/0.653  0.864/0.658   0.850/0.666  0.870/0.656
    DS_utils, DANTE's               0.874/0.715  0.824/0.708   0.877/0.725  0.847/0.737   0.870/0.723  0.838/0.732
    DS_utils, DANTE's, + 200 scenes 0.878/0.716  0.826/0.736   0.873/0.735  0.833/0.726   0.876/0.728  0.831/0.717

(20 and 30 s, no scenes: validation 0.862-0.869 / 0.695-0.706 ours, 0.844-0.854 / 0.639-0.646
DANTE's.) No window raises validation by 0.01 at both T (lesson 10's bar for a variant), so
none is put forward; on test the past lifts T=1 in most rows, and no row comes near
0.90 / 0.76. (With the earlier nine-setting grid: validation 0.890 / 0.712 at 10 s, test
0.829 / 0.623.)
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def temporal_features(dense, index, frame, W: int, step: int, models, ids=None) -> np.ndarray:
    """Past-window features (pairs x (settings + 5)) of one annotated ``frame`` at dense
    position ``index``; ``ids``: the tracks' ids of the frame's people (default its own)."""
    ids = frame.ids if ids is None else ids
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
        a = np.array([loc.get(int(ids[p]), -1) for p in i])
        b = np.array([loc.get(int(ids[p]), -1) for p in j])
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

    from _folds import best_cuts, cut_scores
    from ospace_lib.beyond.affinity import GCFF_GRID, _gcff_models, pair_features, pair_targets
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments.beyond import ALL_DATASETS, _pooled, _scenes
    from ospace_lib.experiments.splits import part_frames, split_parts

    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, nargs="+", default=[3.0, 10.0])
    ap.add_argument("--file", default="CocktailParty",
                    help="the file Cocktail Party's annotated frames are read from (dsutils/CocktailParty: DANTE's)")
    ap.add_argument("--protocol", choices=("cv5", "cv5-dante"), default="cv5",
                    help="the folds: ours (validation the next block) or DANTE's (validation on both sides)")
    ap.add_argument("--scenes", type=int, default=0,
                    help="synthetic scenes added to training (temporal features missing, -1), as the put-forward recipe's 200")
    args = ap.parse_args()
    t0 = time.time()
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    mat = data["CocktailParty"]
    dense = load_dataset("CocktailParty", annotated_only=False)
    at = {f.timestamp: k for k, f in enumerate(dense.frames)}
    cp, track_ids = mat, [f.ids for f in mat.frames]
    if args.file != "CocktailParty":
        # The same 320 annotations in another file (DANTE's, ids 1..6): its people are matched
        # to the .mat's tracks by position, and the features of the past come from those tracks.
        cp = load_dataset(args.file)
        data["CocktailParty"] = cp
        everyone = np.unique(np.concatenate(track_ids))      # the .mat's ids, in order
        theirs = np.unique(np.concatenate([f.ids for f in cp.frames]))
        assert len(theirs) == len(everyone), "the two files hold different people"
        track_ids = []
        for fm, fo in zip(mat.frames, cp.frames):
            ids = everyone[np.searchsorted(theirs, fo.ids)]   # the k-th id of one file is the other's k-th
            if fm.n_people == len(everyone):   # check the match where both files hold everyone
                D = np.linalg.norm(fm.xy[:, None] - fo.xy[None], axis=2)
                assert (fm.ids[D.argmin(0)] == ids).all(), "the two files' people do not match by position"
            track_ids.append(ids)
    cp_no = {id(f): n for n, f in enumerate(cp.frames)}
    models = _gcff_models(tuple(GCFF_GRID), 10)
    static = {}
    width = len(models) + 5      # together at each setting, their mean, distance, facing, near, both tracked

    def feats(f, W):
        if id(f) not in static:
            static[id(f)] = pair_features(f.xy, f.yaw)[0]
        s = static[id(f)]
        if W == 0:
            return s
        if id(f) in cp_no:
            key = (cp_no[id(f)], W)
            if key not in static:
                n = cp_no[id(f)]
                static[key] = temporal_features(dense, at[mat.frames[n].timestamp], f, W, 5, models, track_ids[n])
            x = static[key]
        else:
            x = -np.ones((len(s), width))
        return np.c_[s, x] if len(s) else np.zeros((0, s.shape[1] + width))

    print(f"{'model':<30}{'CP val T=2/3':>13}{'T=1':>7}{'test T=2/3':>12}{'T=1':>7}{'one cut':>9}   test per fold")
    for W in [0] + [int(round(15 * s)) for s in args.seconds]:
        rows = []
        for k in range(1, 6):
            split = f"{args.protocol}-fold{k}"
            tr, va = _pooled(data, cp_split=split)
            tr = tr + (_scenes(args.scenes) if args.scenes else [])
            tr = [f for f in tr if f.n_people >= 2]
            X = np.vstack([feats(f, W) for f in tr])
            y = np.concatenate([pair_targets(f) for f in tr])
            clf = HistGradientBoostingClassifier(max_iter=200, learning_rate=0.1, random_state=0).fit(X, y)
            parts = split_parts(len(cp), split)
            te, cpva = part_frames(cp, parts["test"]), part_frames(cp, parts["val"])
            probs = lambda frames: [clf.predict_proba(feats(f, W))[:, 1] if f.n_people >= 2 else np.zeros(0)
                                    for f in frames]
            cut = best_cuts([va], [probs(va)])       # each T's cut on the pooled validation frames
            v, t = cut_scores(cpva, probs(cpva), cut["2/3"], cut["1"]), cut_scores(te, probs(te), cut["2/3"], cut["1"])
            row = [v[0], t[0], v[1], t[1], t[2]]     # t[2]: T=2/3 on the T=1 cut (one detection)
            rows.append(row)
        r = np.mean(rows, axis=0)
        name = "single frame" if W == 0 else f"causal-temporal, past {W / 15:g} s"
        print(f"{name:<30}{r[0]:>13.3f}{r[2]:>7.3f}{r[1]:>12.3f}{r[3]:>7.3f}{r[4]:>9.3f}   "
              + " ".join(f"{x[1]:.3f}/{x[3]:.3f}" for x in rows), flush=True)
    print(f"({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
