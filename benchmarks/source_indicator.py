"""The pair model told which dataset a frame comes from: a one-hot source as pair features.

Each dataset's annotators draw their own line for who belongs to a group, and the pair
model learns one line for all of them (the synthetic scenes' included). Here each pair row
also carries its frame's source, one column per dataset (Cocktail Party, Coffee Break,
SALSA; the synthetic scenes all zeros), so that the trees can learn each dataset's line
beside what they share. Two ways to use it:

* **told the source**: every real frame, training, validation and scored, carries its own
  dataset's column; a room the model never saw carries zeros, as the scenes do;
* **told no source**: only the training frames carry their source; the validation frames
  that tune the cut and every scored frame carry zeros, so that the sources explain away
  each dataset's own line in training and every prediction is made for "a room of unknown
  conventions".

Judged on the five folds as every fold variant is (lesson 10's bar: the five folds' mean
*validation* F1 up by at least 0.01 at both T), under ``--protocol`` on ``--file``, the test
blocks printed beside; on the paper's test frames (seq80); and by the leave-one-dataset-out
zero-shot mean over the four datasets (the room left out carries zeros either way), the
criterion of the new-room recipe, for each of ``--seeds``.

    python benchmarks/source_indicator.py [--file dsutils/CocktailParty] [--protocol cv5-dante]
                                          [--seeds 0] [--no-folds] [--no-lodo] [--adapt]

``--adapt`` adds, for put forward and told the source, the new-room protocol's adapted cells
(``det.adapt`` on each left-out room's first k frames, scored after the first 20, beside
GCFF tuned on the same frames as ``reports/results.json`` has it) and the paper's test
frames under the report's 0.2 m / 30° (its five draws).

Measured on the AMD machine (``--seeds 0 1 2``, 8 minutes; ``--no-folds --no-lodo --adapt``,
4 minutes), F1 T=2/3 / T=1:

    seed                                       0                1                2            mean
    leave one dataset out, put forward         0.805 / 0.549    0.795 / 0.538    0.796 / 0.553    0.799 / 0.547
                           told the source     0.813 / 0.571    0.805 / 0.576    0.797 / 0.567    0.805 / 0.571
                           told no source      0.805 / 0.575    0.795 / 0.546    0.804 / 0.554    0.801 / 0.558
    five folds, validation, put forward        0.878 / 0.716    0.871 / 0.718    0.876 / 0.717
                           told the source     0.878 / 0.724    0.875 / 0.713    0.876 / 0.718
                           told no source      0.875 / 0.724    0.891 / 0.732    0.886 / 0.733
    five folds, test,       put forward        0.826 / 0.736    0.837 / 0.675    0.822 / 0.741
                           told the source     0.818 / 0.658    0.826 / 0.746    0.825 / 0.746
                           told no source      0.819 / 0.658    0.819 / 0.664    0.826 / 0.678
    paper's test frames,    put forward        0.977 / 0.812    0.968 / 0.789    0.977 / 0.781
                           told the source     0.977 / 0.805    0.977 / 0.805    0.977 / 0.781
                           told no source      0.883 / 0.601    0.859 / 0.625    0.883 / 0.609

Seed 0, put forward against told the source: adapted on k = 5, 10, 20 frames, means
0.772 / 0.574, 0.801 / 0.611, 0.813 / 0.611 against 0.766 / 0.555, 0.784 / 0.577,
0.780 / 0.612 (at least GCFF tuned on the same frames in 7, 6, 5 of 8 cells against
6, 7, 6); under 0.2 m / 30° on the paper's test frames 0.899 / 0.617 against 0.883 / 0.671.

Told the source, the model gains zero-shot in every seed (by 0.006 / 0.024 on the three
seeds' mean, most at T=1 on Cocktail Party and Coffee Break Seq1): with each dataset's line
held in its own column, a room it never saw gets the line the datasets and the scenes share.
But it loses where it is adapted (0.017 / 0.034 at k = 10, 0.033 at T=2/3 at k = 20) and at
T=2/3 under noise (0.016), and on the folds it is level on validation, under lesson 10's
bar. Told no source is level zero-shot and fails on the paper's test frames, where
Cocktail Party's own line is what it needs: the datasets' lines differ that much. Neither
is put forward.
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SOURCES = ("CocktailParty", "CoffeeBreak", "SALSA")
VARIANTS = ("put forward", "told the source", "told no source")


def main():
    import numpy as np

    from _folds import f1s, fold_data, fold_scores
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts

    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="dsutils/CocktailParty")
    ap.add_argument("--protocol", default="cv5-dante", choices=("cv5", "cv5-dante"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--no-folds", action="store_true")
    ap.add_argument("--no-lodo", action="store_true")
    ap.add_argument("--adapt", action="store_true",
                    help="also the new-room protocol's adapted cells (k = 5, 10, 20) and the paper's test frames "
                         "under 0.2 m / 30 degrees of noise, put forward against told the source")
    args = ap.parse_args()
    data, ds, fold_sets = fold_data(args.file)

    every = {}   # id(frame) -> index into SOURCES, every real frame; they stay alive in the datasets
    for name, d in list(data.items()) + [("CocktailParty", ds)]:
        for f in d.frames:
            every[id(f)] = next(i for i, s in enumerate(SOURCES) if name.startswith(s))

    class SourceTold(AffinityDetector):
        told = {}   # id(frame) -> source, the frames that carry theirs; the others carry zeros

        def _features(self, frame, cache=None):
            X = super()._features(frame, cache)
            onehot = np.zeros((len(X), len(SOURCES)))
            if id(frame) in self.told:
                onehot[:, self.told[id(frame)]] = 1.0
            return np.hstack([X, onehot])

    cache = FeatureCache()

    def scored(det, frames):
        """``[F1 at T=2/3, F1 at T=1]``, each T on the detector's own cut."""
        probs = det.frame_probabilities(frames, cache)
        return [f1s(frames, det.predict_frames(frames, T=T, probabilities=probs))[i] for i, T in enumerate(("2/3", "1"))]

    def detectors(tr, va, hidden=(), seed=0):
        """The three variants fit on ``tr`` (cut tuned on ``va``); frames in ``hidden``
        (a room left out) carry zeros in both source variants."""
        hide = {id(f) for f in hidden}
        told = type("Told", (SourceTold,), {"told": {i: s for i, s in every.items() if i not in hide}})
        blind = type("Blind", (SourceTold,), {"told": {id(f): every[id(f)] for f in tr if id(f) in every}})
        return dict(zip(VARIANTS, (AffinityDetector(seed=seed).fit(tr, va, cache=cache),
                                   told(seed=seed).fit(tr, va, cache=cache),
                                   blind(seed=seed).fit(tr, va, cache=cache))))

    for seed in args.seeds:
        print(f"seed {seed}", flush=True)
        if not args.no_folds:
            rows = fold_scores(ds, args.protocol, lambda split: detectors(*B._pair_training(fold_sets, cp_split=split),
                                                                          seed=seed), cache)
            print(f"  five folds, {args.file}, {args.protocol}: F1 T=2/3 / T=1 (each T on its cut), "
                  "then T=2/3 on the T=1 cut")
            for label, r in rows.items():
                v, t = r["validation"], r["test"]
                print(f"    {label:<16} validation {v[0]:.3f} / {v[1]:.3f} ({v[2]:.3f})   "
                      f"test {t[0]:.3f} / {t[1]:.3f} ({t[2]:.3f})   test folds at T=2/3 "
                      + " ".join(f"{f[0]:.3f}" for f in r["test_folds"]), flush=True)
            cp = data["CocktailParty"]
            test = part_frames(cp, split_parts(len(cp), "seq80")["test"])
            dets = detectors(*B._pair_training(data), seed=seed)
            print("  paper's test frames: " + "   ".join(
                f"{label} {a:.3f} / {b:.3f}" for label, d in dets.items() for a, b in [scored(d, test)]), flush=True)
        if not args.no_lodo:
            f1 = {label: {} for label in VARIANTS}
            for names in B.LODO.values():
                kept = [n for n in B.ALL_DATASETS if n not in names]
                left = [f for n in names for f in data[n].frames]
                for label, d in detectors(*B._pair_training(data, kept), hidden=left, seed=seed).items():
                    for n in names:
                        f1[label][n] = scored(d, list(data[n].frames))
            for label, r in f1.items():
                m = np.mean(list(r.values()), axis=0)
                print(f"  leave one dataset out, zero-shot, {label:<16} mean {m[0]:.3f} / {m[1]:.3f}   "
                      + "  ".join(f"{n} {a:.3f} / {b:.3f}" for n, (a, b) in r.items()), flush=True)
        if args.adapt:
            adapted_rows(data, detectors, scored, seed)
            noisy_rows(data, detectors, scored, every, seed)
    return 0


def adapted_rows(data, detectors, scored, seed):
    """The new-room protocol's adapted cells: each room's detector (trained without it)
    adapted on its first k frames, scored on the frames after the first 20, beside GCFF
    tuned on the same k frames as ``reports/results.json`` holds it."""
    import json

    import numpy as np

    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.newroom import FIRST, KS

    report = json.loads((ROOT / "reports" / "results.json").read_text())["experiments"]

    def gcff(name, d):
        e = [x for x in report if x["name"] == name and x["dataset"] == d and x["split"] == "newroom"]
        return e[0] if e else None

    cells = {}
    for names in B.LODO.values():
        kept = [n for n in B.ALL_DATASETS if n not in names]
        left = [f for n in names for f in data[n].frames]
        dets = detectors(*B._pair_training(data, kept), hidden=left, seed=seed)
        for n in names:
            frames = list(data[n].frames)
            for k in KS:
                g = [gcff(f"gcff-newroom-k{k}", n), gcff(f"gcff-newroom-k{k}-T1", n)]
                ref = [g[0]["T=2/3"]["f1"], g[1]["T=1"]["f1"]]
                for label in VARIANTS[:2]:
                    cells.setdefault((label, k), {})[n] = (scored(dets[label].adapt(frames[:k]), frames[FIRST:]), ref)
    for (label, k), r in cells.items():
        m = np.mean([a for a, _ in r.values()], axis=0)
        won = sum(a[i] >= b[i] - 1e-9 for a, b in r.values() for i in (0, 1))
        print(f"  adapted on k = {k:>2}, {label:<16} mean {m[0]:.3f} / {m[1]:.3f}, at least GCFF tuned in {won} of "
              f"{2 * len(r)} cells   " + "  ".join(f"{n} {a[0]:.3f} / {a[1]:.3f} (GCFF {b[0]:.3f} / {b[1]:.3f})"
                                               for n, (a, b) in r.items()), flush=True)


def noisy_rows(data, detectors, scored, every, seed):
    """The paper's test frames under the report's 0.2 m / 30 degrees (its five draws),
    Cocktail Party's frames told their source."""
    import numpy as np

    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.robustness import perturbed_sets
    from ospace_lib.experiments.splits import part_frames, split_parts

    cp = data["CocktailParty"]
    test = part_frames(cp, split_parts(len(cp), "seq80")["test"])
    draws = perturbed_sets(test, draws=5, seed=0)[(0.2, 30, 0.0)]
    for fr in draws:
        every.update({id(f): 0 for f in fr})
    dets = detectors(*B._pair_training(data), seed=seed)
    print("  paper's test frames, 0.2 m / 30 degrees, five draws: " + "   ".join(
        f"{label} {m[0]:.3f} / {m[1]:.3f}" for label in VARIANTS[:2]
        for m in [np.mean([scored(dets[label], fr) for fr in draws], axis=0)]), flush=True)


if __name__ == "__main__":
    sys.exit(main())
