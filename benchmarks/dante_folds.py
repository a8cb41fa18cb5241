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

With ``--with-others K`` the training frames of every fold also hold the other datasets'
(Coffee Break Seq1 and Seq2, SALSA): their ``seq80`` training parts as the put-forward pair
model reads them, SALSA's thinned a further K times (K = 8 keeps one fold at about five
minutes); validation stays the fold's Cocktail Party frames. It asks whether DANTE gains
from every dataset, as the pair trees do, or does best on Cocktail Party alone. With
``--scenes N`` they also hold N synthetic scenes drawn as the put-forward model's are
(``ospace_lib.beyond.scenes``, the same seed; N = 200 gives exactly its scenes).

With several ``--seeds`` it also prints a model search as DANTE's authors ran one (they
kept, for each fold, the best of many runs): for each fold the seed with the best
validation F1 at T=1, scored on test with each T's own threshold and, as their saved
results are scored, with the one detection tuned for T=1 at both T (``test_one_detection``
in ``--out``); beside it the mean over every seed.

With ``--authors-architectures`` each fold trains the network DANTE's authors kept for
that fold (:data:`AUTHORS_ARCHITECTURES`) instead of fold 1's, with our training (learning
rate, epochs) as it is; the widest take up to five minutes a fold.

``--lr``, ``--max-epochs`` and ``--patience`` change the training (the reference's own:
``--lr 1e-4 --max-epochs 600``; with ``--patience 100`` a fold takes three to six minutes).

Not part of the test suite (about a minute a fold on an idle two-core machine; 20 folds).

    python benchmarks/dante_folds.py [--out /tmp/dante_folds.json] [--data NAME ...] [--protocol P ...]
        [--seeds 0 1 2] [--folds 1 2 3 4 5] [--save-dir DIR]
        [--with-others K] [--scenes N] [--authors-architectures]
        [--lr LR] [--max-epochs N] [--patience N]

Results already in ``--out`` are kept (a rerun only trains the folds that are missing).
"""

import argparse
import json
import os
import sys
import time


#: The network DANTE's authors kept for each Cocktail Party fold (their saved
#: architecture notes, fold 1 to 5): dyad ("individual") and context ("global") widths,
#: dense widths, L2 ("reg") and dropout. Fold 1's is our default.
AUTHORS_ARCHITECTURES = (
    dict(dyad_filters=(16, 64), context_filters=(64, 128), dense_units=(512, 256), l2=1e-7, dropout=0.13),
    dict(dyad_filters=(16,), context_filters=(32, 256), dense_units=(512, 128, 64), l2=7.943282347242822e-05,
         dropout=0.07),
    dict(dyad_filters=(16, 64), context_filters=(32, 256, 1024), dense_units=(1024, 256), l2=5.011872336272725e-06,
         dropout=0.13),
    dict(dyad_filters=(32,), context_filters=(16, 128, 512), dense_units=(1024, 256, 256), l2=7.943282347242822e-05,
         dropout=0.15),
    dict(dyad_filters=(32, 32), context_filters=(16, 256), dense_units=(1024, 256), l2=1e-7, dropout=0.13),
)


def other_training_frames(salsa_every: int) -> list:
    """The other datasets' training frames for ``--with-others``: each one's ``seq80``
    training part as the pair model reads it, SALSA's thinned ``salsa_every`` times more."""
    from ospace_lib import load_dataset
    from ospace_lib.experiments import beyond as B

    out = []
    for n in B.OTHER_DATASETS:
        train, _ = B._parts(load_dataset(n), "seq80")
        out += list(train[::salsa_every] if n == "SALSA" else train)
    return out


def run_fold(ds, protocol, k, seed, save=None, extra_train=(), detector_kw=None):
    import numpy as np

    from ospace_lib.baselines import dante as D
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    p = split_parts(len(ds), f"{protocol}-fold{k}")
    train, val, test = (part_frames(ds, p[x]) for x in ("train", "val", "test"))
    t = time.perf_counter()
    det = D.DanteDetector(seed=seed, **(detector_kw or {})).fit(list(train) + list(extra_train), val)
    sec = time.perf_counter() - t
    if save:
        det.save(save)
    truth = [f.groups for f in test]
    found = {T: det.predict_frames(test, T=T) for T in ("2/3", "1")}
    out = {T: score_both(truth, found[T])[f"T={T}"].f1 for T in found}
    one = score_both(truth, found["1"])   # the one detection DANTE's authors score, at both T
    thr0 = D.DanteDetector._table(test, truth, det.frame_sets(test))

    def mse(frames):
        pr = np.concatenate([det._pair_probabilities(f.xy, f.yaw) for f in frames])
        y = np.concatenate([D.pair_targets(f) for f in frames])
        return float(np.mean((pr - y) ** 2))

    h = det.history
    return {"fold": k, "seed": seed, "test": out, "test_one_detection": {T: one[f"T={T}"].f1 for T in ("2/3", "1")},
            "test_threshold0": {T: thr0[T][0.0] for T in thr0},
            "val_tuned": h["val_f1_tuned"], "thresholds": det.thresholds_, "epochs": h["epochs"],
            "best_epoch": h["best_epoch"], "seconds": round(sec, 1),
            "mse": {"train": mse(train), "val": mse(val), "test": mse(test)},
            "val_f1_1_per_epoch": h["val_f1_1"]}


def search_summary(results, prefix, seeds, tag=""):
    """Print a model search as DANTE's authors ran one: for each fold, the seed with the
    best validation F1 at T=1, its test F1 with each T's own threshold and with the one
    detection tuned for T=1 scored at both T; beside the mean over the seeds."""
    from ospace_lib.reference import DANTE_MEAN

    runs = [{r["fold"]: r for r in results.get(f"{prefix} seed{s}{tag}", [])} for s in seeds]
    if any(sorted(r) != [1, 2, 3, 4, 5] or any("test_one_detection" not in x for x in r.values()) for r in runs):
        return
    TS = ("2/3", "1")
    best = [max((r[k] for r in runs), key=lambda x: (x["val_tuned"]["1"], -x["seed"])) for k in range(1, 6)]
    mean = lambda rows, field: [sum(x[field][T] for x in rows) / len(rows) for T in TS]  # noqa: E731
    every = [x for r in runs for x in r.values()]
    print(f"{prefix}{tag}, seeds {' '.join(map(str, seeds))}:")
    for label, rows in (("every seed, mean", every), ("the best seed of each fold by validation F1 at T=1", best)):
        a, b = mean(rows, "test"), mean(rows, "test_one_detection")
        print(f"  {label}: each T its own threshold {a[0]:.3f} / {a[1]:.3f}; one detection {b[0]:.3f} / {b[1]:.3f}")
    print(f"  seeds kept: {[x['seed'] for x in best]}; authors {DANTE_MEAN[0]:.3f} / {DANTE_MEAN[1]:.3f}", flush=True)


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
    ap.add_argument("--with-others", type=int, default=0, metavar="K",
                    help="also train on the other datasets, SALSA thinned K more times (0: Cocktail Party alone)")
    ap.add_argument("--scenes", type=int, default=0, metavar="N",
                    help="also train on N synthetic scenes (0: none)")
    ap.add_argument("--authors-architectures", action="store_true",
                    help="each fold trains the network DANTE's authors kept for it (default: fold 1's for all)")
    ap.add_argument("--lr", type=float, default=None, help="Adam's learning rate (default: DanteDetector's)")
    ap.add_argument("--max-epochs", type=int, default=None, help="default: DanteDetector's")
    ap.add_argument("--patience", type=int, default=None, help="default: DanteDetector's")
    args = ap.parse_args()
    if args.with_others < 0 or args.scenes < 0:
        ap.error("--with-others and --scenes must be 0 or more")
    from ospace_lib.experiments import beyond as B

    extra = (other_training_frames(args.with_others) if args.with_others else []) + (
        B._scenes(args.scenes) if args.scenes else [])
    tag = (f" +others/{args.with_others}" if args.with_others else "") + (
        f" +scenes/{args.scenes}" if args.scenes else "") + (" +authors-arch" if args.authors_architectures else "")
    training = {k: v for k, v in (("lr", args.lr), ("max_epochs", args.max_epochs), ("patience", args.patience))
                if v is not None}
    tag += "".join(f" {k}={v:g}" for k, v in training.items())
    results = json.load(open(args.out)) if os.path.exists(args.out) else {}
    for name in args.data:
        ds = load_dataset(name)
        for protocol in args.protocol:
            for seed in args.seeds:
                key = f"{name} {protocol} seed{seed}{tag}"
                rows = {r["fold"]: r for r in results.get(key, [])}
                for k in args.folds:
                    if k in rows:
                        continue
                    save = None
                    if args.save_dir:
                        os.makedirs(args.save_dir, exist_ok=True)
                        save = os.path.join(args.save_dir, f"{name.replace('/', '_')}_{protocol}_seed{seed}{tag.replace(' +', '_').replace(' ', '_').replace('/', '')}_fold{k}.npz")
                    arch = dict(AUTHORS_ARCHITECTURES[k - 1]) if args.authors_architectures else {}
                    rows[k] = run_fold(ds, protocol, k, seed, save, extra, {**arch, **training})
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
                    one = [sum(r["test_one_detection"][T] for r in done) / 5 for T in ("2/3", "1")] \
                        if all("test_one_detection" in r for r in done) else None
                    print(f"{key} mean: {m[0]:.3f} / {m[1]:.3f} (authors {DANTE_MEAN[0]:.3f} / {DANTE_MEAN[1]:.3f})"
                          + (f"; one detection {one[0]:.3f} / {one[1]:.3f}" if one else ""), flush=True)
            if len(args.seeds) > 1:
                search_summary(results, f"{name} {protocol}", args.seeds, tag)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
