"""How far the pair model's own linkage trees could go on the five folds: bounds on the cut.

For each of Cocktail Party's five sequential folds (``cv5``: test block k, validation the
next block), the put-forward pair detector is trained as ``make reproduce`` trains it
(every dataset, the synthetic scenes, Cocktail Party without the fold's test and
validation blocks). On the fold's 64 test frames, with the average-linkage tree of each
frame left as it is, three cuts are scored (F1 at T=2/3 and T=1, means over the folds):

* **the model**: the cut chosen on the validation blocks (what the report scores);
* **one cut a block, in hindsight**: the single cut of the grid that scores best on the
  test block itself, what a perfect per-room (here: per-block) calibration could reach;
* **one cut a frame, in hindsight**: for every frame the cut of the grid that scores
  best on that frame, an upper bound of any rule that picks a cut per frame from the
  same trees.

The gap between the first two says how much a better global calibration could give; the
gap to the third, how much lies in per-frame decisions. Not a test: about two minutes
(five trainings).

    python benchmarks/fold_bounds.py [--json out.json]
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main():
    import numpy as np

    from ospace_lib import load_dataset
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.beyond.linkage import cut_path, linkage_path
    from ospace_lib.experiments.beyond import ALL_DATASETS, _pair_training
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    cp = data["CocktailParty"]
    cache = FeatureCache()
    cuts = AffinityDetector.CUTS
    rows = []
    print(f"{'fold':>5}{'model':>16}{'one cut a block':>18}{'one cut a frame':>18}")
    for k in range(1, 6):
        split = f"cv5-fold{k}"
        det = AffinityDetector(seed=0).fit(*_pair_training(data, cp_split=split), cache=cache)
        test = cp.frames[split_parts(len(cp), split)["test"]]
        truth = [f.groups for f in test]
        probs = det.frame_probabilities(test, cache)
        paths = [linkage_path(f.n_people, p) for f, p in zip(test, probs)]
        cand = {c: [labels_to_groups(f.ids, cut_path(f.n_people, pa, c)) for f, pa in zip(test, paths)]
                for c in cuts}
        row = {"fold": k}
        for T in ("2/3", "1"):
            key = f"T={T}"
            model = score_both(truth, det.predict_frames(test, T=T, probabilities=probs))[key].f1
            block = {c: score_both(truth, cand[c])[key].f1 for c in cuts}
            best = max(block.values())
            frame = []
            for q, f in enumerate(test):
                frame.append(max((cand[c][q] for c in cuts), key=lambda g: score_both([f.groups], [g])[key].f1))
            row[T] = {"model": model, "cut": det.thresholds_[T], "block_best": best,
                      "block_cut": float(max(block, key=block.get)), "frame_best": score_both(truth, frame)[key].f1}
        rows.append(row)
        print(f"{k:>5}" + "".join(f"{row['2/3'][m]:>10.3f} / {row['1'][m]:.3f}" for m in ("model", "block_best", "frame_best")),
              flush=True)
    mean = {T: {m: float(np.mean([r[T][m] for r in rows])) for m in ("model", "block_best", "frame_best")}
            for T in ("2/3", "1")}
    print(f"{'mean':>5}" + "".join(f"{mean['2/3'][m]:>10.3f} / {mean['1'][m]:.3f}" for m in ("model", "block_best", "frame_best")))
    if args.json:
        Path(args.json).write_text(json.dumps({"folds": rows, "mean": mean}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
