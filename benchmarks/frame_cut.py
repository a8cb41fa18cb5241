"""A cut chosen frame by frame: can a second model read where each frame's tree should be cut?

The bounds of ``fold_bounds.py`` say the pair model's linkage trees hold nearly right
partitions (the best cut of each frame, in hindsight, gives 0.958 / 0.778 on the five
folds' test blocks) and that one cut for a whole block cannot get there. This script
learns the per-frame decision. For every frame and every cut of the grid it describes the
partition that cut gives (the cut and its distance from the model's global cut, how many
groups and people alone, the largest group, the merge heights just above and below the
cut, the weakest pair kept inside a group and the strongest pair left between groups, the
frame's size and its mean pair probability) and regresses that frame's precision plus
recall at each T (the metric averages both over frames, so a frame's best cut is the one
with the highest sum). The regressor is trained on the real training frames with
cross-fitted pair probabilities (each half of every dataset's training frames scored by
trees trained on the other half and the synthetic scenes), so that it sees trees on frames
they did not train on. Each frame of a block then takes the cut with the highest predicted
sum, within ``--window`` of the global cut.

Our five folds (``cv5``, the ``.mat``); judged on Cocktail Party's validation blocks, which
neither the trees nor the regressor read (by default the global cut is tuned on the pooled
validation frames, these blocks included, which favours it; ``--blind`` tunes it without
them, ``--halves`` on one half of each block and scores the other); the test blocks are
printed beside, not used to choose.

    python benchmarks/frame_cut.py [--window 0.2] [--blind | --halves] [--file NAME] [--protocol cv5|cv5-dante]
                                   [--json out.json]

About two minutes on one core (fifteen trainings). Measured on the AMD machine, F1 T=2/3 /
T=1, means of the five folds, Cocktail Party's validation blocks then the test blocks:

    global cut tuned on                      rule                 validation       test
    every validation frame (the model)       global               0.879 / 0.695    0.830 / 0.610
                                             per frame, 0.2       0.873 / 0.670    0.856 / 0.624
                                             per frame, 0.1       0.866 / 0.683    0.858 / 0.626
    the other datasets' (--blind)            global               0.859 / 0.638    0.855 / 0.586
                                             per frame, 0.2       0.875 / 0.671    0.857 / 0.620
                                             per frame, 0.1       0.871 / 0.662    0.860 / 0.605
    one half of the block (--halves)         global               0.869 / 0.689    0.830 / 0.610
                                             per frame, 0.2       0.874 / 0.673    0.859 / 0.628
                                             per frame, 0.1       0.866 / 0.682    0.857 / 0.628

The first rows favour the global cut (tuned on the frames it is scored on), the --blind
rows favour the per-frame choice (the global cut never sees Cocktail Party's line, which
the choice partly reads back from the trees); --halves is the fair comparison, as
``fold_bounds.py`` makes it, and there the per-frame choice is not above the global cut at
both T (+0.005 / -0.016 and -0.003 / -0.007). The test blocks gain (fold 3 most: 0.653 ->
0.78 at T=2/3), but validation does not choose it, so it is not put forward. Under DANTE's
protocol (``--protocol cv5-dante --halves``, window 0.2) it does not either: on the ``.mat``
0.851 / 0.642 against 0.847 / 0.636 on validation (test 0.860 / 0.636 against
0.855 / 0.603), on DANTE's file (``--file dsutils/CocktailParty``) 0.854 / 0.690 against
0.878 / 0.713 (test 0.858 / 0.719 against 0.826 / 0.736).
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def partition_rows(frame, prob, cuts):
    """The partition of each cut of the frame's tree (one linkage run): its labels and a
    row of features ``[cut, the rest of the module docstring's]`` (the distance from the
    global cut is :func:`design`'s)."""
    import numpy as np

    from ospace_lib.beyond.linkage import cut_path, linkage_path

    n = frame.n_people
    path = linkage_path(n, prob)
    heights = np.array([h for h, _, _ in path] + [-1.0])
    P = np.zeros((n, n))
    P[np.triu_indices(n, 1)] = prob
    P = P + P.T
    rows, labels = [], []
    for t in cuts:
        lab = cut_path(n, path, t)
        same = lab[:, None] == lab[None, :]
        off = ~np.eye(n, dtype=bool)
        inside, between = P[same & off], P[~same]
        sizes = np.bincount(lab)
        above = heights[heights > t]
        below = heights[heights <= t]
        rows.append([t, n, (sizes >= 2).sum(), (sizes == 1).sum(), sizes.max(),
                     above.min() if len(above) else 1.0, below.max() if len(below) else 0.0,
                     inside.min() if len(inside) else 1.0, between.max() if len(between) else 0.0,
                     prob.mean()])
        labels.append(lab)
    return np.array(rows), labels


def design(rows, t_index: int, global_cut: float):
    """The regressor's columns: which T, the cut, its distance from that T's global cut,
    the partition's features."""
    import numpy as np

    return np.c_[np.full(len(rows), t_index), rows[:, :1], rows[:, :1] - global_cut, rows[:, 1:]]


def alternate_halves(frames, run: int = 8) -> list:
    """``frames`` split into two halves of alternate runs of ``run`` frames."""
    return [[f for i, f in enumerate(frames) if (i // run) % 2 == h] for h in (0, 1)]


def main():
    import numpy as np
    from sklearn.ensemble import HistGradientBoostingRegressor

    from ospace_lib.beyond.affinity import THRESHOLDS, AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import match_frame, score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--window", type=float, default=0.2, help="how far from the global cut a frame's cut may go")
    ap.add_argument("--blind", action="store_true",
                    help="tune the global cut without Cocktail Party's validation block, so neither rule has read it")
    ap.add_argument("--file", default="CocktailParty", help="Cocktail Party's file (dsutils/CocktailParty: DANTE's)")
    ap.add_argument("--protocol", choices=("cv5", "cv5-dante"), default="cv5")
    ap.add_argument("--halves", action="store_true",
                    help="judge on validation as fold_bounds.py does: cut tuned on one half of the block, scored on the other")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    t0 = time.time()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    if args.file != "CocktailParty":
        data["CocktailParty"] = load_dataset(args.file)
    cp = data["CocktailParty"]
    cache = FeatureCache()
    cuts = [float(t) for t in THRESHOLDS]
    Ts = ("2/3", "1")

    def per_frame_scores(frames, probs, det):
        """Rows of every (frame, T, cut) for the regressor and, in the same order, the
        frame's precision + recall at that T and cut."""
        X, y = [], []
        for f, p in zip(frames, probs):
            rows, labs = partition_rows(f, p, cuts)
            for t, T in enumerate(Ts):
                X.append(design(rows, t, det.thresholds_[T]))
                for lab in labs:
                    c = match_frame(f.groups, labels_to_groups(f.ids, lab), T)
                    y.append(c.precision + c.recall)
        return X, y

    def score(frames, probs, reg, g):
        """F1 of ``frames`` at each T: the global cut ``g[T]`` and the per-frame choice."""
        truth = [f.groups for f in frames]
        parts = [partition_rows(f, p, cuts) if f.n_people >= 2 else None for f, p in zip(frames, probs)]
        out = {}
        for t, T in enumerate(Ts):
            chosen, glob = [], []
            for f, part in zip(frames, parts):
                if part is None:
                    chosen.append([])
                    glob.append([])
                    continue
                rows, labs = part
                pred = reg.predict(design(rows, t, g[T]))
                pred[np.abs(np.array(cuts) - g[T]) > args.window + 1e-9] = -np.inf
                chosen.append(labels_to_groups(f.ids, labs[int(np.argmax(pred))]))
                glob.append(labels_to_groups(f.ids, labs[cuts.index(g[T])]))
            out[f"global T={T}"] = score_both(truth, glob)[f"T={T}"].f1
            out[f"per-frame T={T}"] = score_both(truth, chosen)[f"T={T}"].f1
        return out

    rows = []
    for k in range(1, 6):
        split = f"{args.protocol}-fold{k}"
        tr, va = B._pair_training(data, cp_split=split)
        parts = split_parts(len(cp), split)
        block = part_frames(cp, parts["val"])
        ids = {id(f) for f in block}
        others = [f for f in va if id(f) not in ids]    # every other dataset's validation frames
        det = AffinityDetector(seed=0).fit(tr, others if args.halves or args.blind else va, cache=cache)
        # cross-fitted probabilities of the real training frames: alternate runs of 8 frames
        real = B._pooled(data, cp_split=split)[0]
        halves = alternate_halves(real)
        Xtr, ytr = [], []
        for h in (0, 1):
            other = AffinityDetector(seed=0).fit(halves[1 - h] + B._scenes(), cache=cache)
            frames = [f for f in halves[h] if f.n_people >= 2]
            X, y = per_frame_scores(frames, other.frame_probabilities(frames, cache), det)
            Xtr += X
            ytr += y
        reg = HistGradientBoostingRegressor(max_iter=200, learning_rate=0.05, random_state=0).fit(
            np.vstack(Xtr), np.array(ytr))

        row = {"fold": k}
        if args.halves:
            # the global cut tuned on the other datasets' validation frames and one half of the
            # block (alternate runs of 8 frames), both rules scored on the other half, both ways
            sides = alternate_halves(block)
            got = []
            for h in (0, 1):
                det.tune(others + sides[h], cache)
                got.append(score(sides[1 - h], det.frame_probabilities(sides[1 - h], cache), reg, det.thresholds_))
            row.update({f"val {key}": float(np.mean([g[key] for g in got])) for key in got[0]})
            det.tune(va, cache)   # test: the cut tuned as the model tunes it
        else:
            row.update({f"val {key}": v for key, v in
                        score(block, det.frame_probabilities(block, cache), reg, det.thresholds_).items()})
        test = part_frames(cp, parts["test"])
        row.update({f"test {key}": v for key, v in
                    score(test, det.frame_probabilities(test, cache), reg, det.thresholds_).items()})
        rows.append(row)
        print(f"fold {k}: " + "  ".join(f"{key} {v:.3f}" for key, v in row.items() if key != "fold"), flush=True)
    keys = [key for key in rows[0] if key != "fold"]
    mean = {key: float(np.mean([r[key] for r in rows])) for key in keys}
    print(f"{'':<12}{'validation T=2/3':>18}{'T=1':>7}{'test T=2/3':>12}{'T=1':>7}")
    for rule in ("global", "per-frame"):
        print(f"{rule:<12}{mean[f'val {rule} T=2/3']:>18.3f}{mean[f'val {rule} T=1']:>7.3f}"
              f"{mean[f'test {rule} T=2/3']:>12.3f}{mean[f'test {rule} T=1']:>7.3f}")
    print(f"({time.time() - t0:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps({"window": args.window, "folds": rows, "mean": mean}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
