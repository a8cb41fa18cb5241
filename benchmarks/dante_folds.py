"""DANTE (ours) on Cocktail Party, five folds, under DANTE's protocol and ours, on both files.

For each Cocktail Party file (the GCFF ``.mat`` one, ``CocktailParty``, and the DS_utils
text one, ``dsutils/CocktailParty``, the file DANTE's authors used) and each protocol
(``cv5-dante``: validation sandwiching the test block; ``cv5``: validation the next
block), a :class:`~ospace_lib.baselines.dante.DanteDetector` with the default
hyper-parameters is trained on each fold's training frames, the epoch with the best
validation F1 at T=1 kept and the thresholds tuned on the validation frames, then
scored on the fold's test frames: F1 at T=2/3 (with the T=2/3 threshold) and at T=1
(with the T=1 threshold). Also recorded: test F1 with threshold 0 (the reference's rule,
every dominant set a group), validation F1, the pair-level MSE of train, validation and
test frames, and the seconds each fold took. The authors' saved results
(:data:`ospace_lib.reference.DANTE_FOLDS`) are printed beside ours.

Not part of the test suite (about a minute a fold on an idle two-core machine; 20 folds).

    python benchmarks/dante_folds.py [--out /tmp/dante_folds.json] [--data NAME ...] [--protocol P ...]
        [--seeds 0 1 2] [--folds 1 2 3 4 5] [--save-dir DIR]

Results already in ``--out`` are kept (a rerun only trains the folds that are missing).
"""

import argparse
import json
import os
import sys
import time


def run_fold(ds, protocol, k, seed, save=None):
    import numpy as np

    from ospace_lib.baselines import dante as D
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    p = split_parts(len(ds), f"{protocol}-fold{k}")
    train, val, test = (part_frames(ds, p[x]) for x in ("train", "val", "test"))
    t = time.perf_counter()
    det = D.DanteDetector(seed=seed).fit(train, val)
    sec = time.perf_counter() - t
    if save:
        det.save(save)
    truth = [f.groups for f in test]
    out = {T: score_both(truth, det.predict_frames(test, T=T))[f"T={T}"].f1 for T in ("2/3", "1")}
    thr0 = D.DanteDetector._table(test, truth, det.frame_sets(test))

    def mse(frames):
        pr = np.concatenate([det._pair_probabilities(f.xy, f.yaw) for f in frames])
        y = np.concatenate([D.pair_targets(f) for f in frames])
        return float(np.mean((pr - y) ** 2))

    h = det.history
    return {"fold": k, "seed": seed, "test": out, "test_threshold0": {T: thr0[T][0.0] for T in thr0},
            "val_tuned": h["val_f1_tuned"], "thresholds": det.thresholds_, "epochs": h["epochs"],
            "best_epoch": h["best_epoch"], "seconds": round(sec, 1),
            "mse": {"train": mse(train), "val": mse(val), "test": mse(test)},
            "val_f1_1_per_epoch": h["val_f1_1"]}


def main():
    from ospace_lib import load_dataset
    from ospace_lib.reference import DANTE_FOLDS, DANTE_MEAN

    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="/tmp/dante_folds.json")
    ap.add_argument("--data", nargs="+", default=["CocktailParty", "dsutils/CocktailParty"])
    ap.add_argument("--protocol", nargs="+", default=["cv5-dante", "cv5"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--folds", nargs="+", type=int, default=[1, 2, 3, 4, 5])
    ap.add_argument("--save-dir", default=None, help="also write each fold's checkpoint here")
    args = ap.parse_args()
    results = json.load(open(args.out)) if os.path.exists(args.out) else {}
    for name in args.data:
        ds = load_dataset(name)
        for protocol in args.protocol:
            for seed in args.seeds:
                key = f"{name} {protocol} seed{seed}"
                rows = {r["fold"]: r for r in results.get(key, [])}
                for k in args.folds:
                    if k in rows:
                        continue
                    save = None
                    if args.save_dir:
                        os.makedirs(args.save_dir, exist_ok=True)
                        save = os.path.join(args.save_dir, f"{name.replace('/', '_')}_{protocol}_seed{seed}_fold{k}.npz")
                    rows[k] = run_fold(ds, protocol, k, seed, save)
                    r = rows[k]
                    print(f"{key} fold {k}: test {r['test']['2/3']:.3f} / {r['test']['1']:.3f} (authors "
                          f"{DANTE_FOLDS[k - 1][0]:.3f} / {DANTE_FOLDS[k - 1][1]:.3f}), val {r['val_tuned']['2/3']:.3f} / "
                          f"{r['val_tuned']['1']:.3f}, epoch {r['best_epoch']} of {r['epochs']}, {r['seconds']:.0f} s",
                          flush=True)
                    results[key] = [rows[f] for f in sorted(rows)]
                    json.dump(results, open(args.out, "w"), indent=1)
                done = [rows[f] for f in sorted(rows)]
                if len(done) == 5:
                    m = [sum(r["test"][T] for r in done) / 5 for T in ("2/3", "1")]
                    print(f"{key} mean: {m[0]:.3f} / {m[1]:.3f} (authors {DANTE_MEAN[0]:.3f} / {DANTE_MEAN[1]:.3f})",
                          flush=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
