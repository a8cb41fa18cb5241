"""DANTE combined with the pair trees under DANTE's protocol: one affinity, both networks.

For each of Cocktail Party's five folds under DANTE's protocol (``cv5-dante``: validation
the frames on each side of the test block), DANTE (ours, default hyper-parameters) and
the put-forward pair detector are trained on the fold's training frames (the pair
detector with the other datasets and the synthetic scenes, as ``make reproduce`` trains
it). With ``--seeds N`` DANTE is trained with seeds 0 .. N-1 (each keeping its own best
epoch, as DANTE does) and its affinity is the mean of the N networks': a seed ensemble.

Each pair's affinity is then ``w * p_trees + (1 - w) * p_dante`` for ``w`` in (0, 0.25,
0.5, 0.75, 1), and the groups come from either decoder:

* **dominant sets** (DANTE's): sets peeled from the frame, kept when their cohesion
  reaches a threshold (DANTE's grid);
* **average linkage** (the trees'): merged while the mean affinity between two groups is
  at least the cut (the trees' grid).

Per fold and per T, ``w`` and the threshold or cut are chosen by F1 on the validation
frames (ties: ``w`` nearest 0.5, then the threshold nearest 0.5); the test block scores
the choice. Printed beside it, on the same test frames, and not used to choose:

* each detector alone: DANTE seed 0 as it predicts (its own thresholds), DANTE's seeds
  averaged (``w = 0``, dominant sets, the threshold chosen on validation), and the trees
  with the cut tuned on every dataset's validation frames, as the report's rows;
* a **bound**: for each fixed ``w`` and decoder, the best threshold of each test block
  in hindsight (a perfect per-block calibration), mean of the five folds.

    python benchmarks/dante_ensemble.py [--file CocktailParty | dsutils/CocktailParty]
                                        [--seeds N] [--workers W] [--json out.json]

Not a test: with one seed about eight minutes a file on the 2-core CPU; each DANTE
training takes 30-75 s, run ``--workers`` at a time (default 2, one torch thread each).
"""

import argparse
import json
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)
DECODERS = ("dominant sets", "average linkage")


def _dante_affinities(file: str, k: int, seed: int) -> tuple:
    """Train DANTE (``seed``) on fold ``k`` of ``file``; its symmetric affinity matrices on
    the fold's validation and test frames, and its own test groups per T (a module-level
    function, for the spawned workers)."""
    from ospace_lib import load_dataset
    from ospace_lib.baselines.dante import DanteDetector
    from ospace_lib.experiments.splits import part_frames, split_parts

    t = time.time()
    ds = load_dataset(file)
    p = split_parts(len(ds), f"cv5-dante-fold{k}")
    val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
    dante = DanteDetector(seed=seed).fit(part_frames(ds, p["train"]), val)
    mats = [[dante.affinity(f.xy, f.yaw) for f in frames] for frames in (val, test)]
    own = {T: dante.predict_frames(test, T=T) for T in ("2/3", "1")}
    print(f"  DANTE fold {k} seed {seed}: {time.time() - t:.0f} s, epoch {dante.history['best_epoch']}",
          file=sys.stderr, flush=True)
    return mats[0], mats[1], own


def main():
    import numpy as np

    from ospace_lib import load_dataset
    from ospace_lib.baselines.dante import THRESHOLDS, _labels, dominant_sets, groups_from_sets
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="CocktailParty", help="CocktailParty (the .mat) or dsutils/CocktailParty")
    ap.add_argument("--seeds", type=int, default=1, help="DANTE networks averaged (seeds 0 .. N-1)")
    ap.add_argument("--workers", type=int, default=2, help="DANTE trainings run side by side")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    if args.seeds < 1 or args.workers < 1:
        ap.error("--seeds and --workers must be at least 1")
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    ds = load_dataset(args.file)
    data["CocktailParty"] = ds  # the pair detector trains on the same file as DANTE
    cache = FeatureCache()

    t = time.time()
    jobs = [(args.file, k, s) for k in range(1, 6) for s in range(args.seeds)]
    if args.workers == 1:
        trained = [_dante_affinities(*j) for j in jobs]
    else:
        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            trained = list(pool.map(_dante_affinities, *zip(*jobs)))
    trained = dict(zip([(k, s) for _, k, s in jobs], trained))
    print(f"DANTE: {len(jobs)} trainings, {time.time() - t:.0f} s", flush=True)

    grids = {"dominant sets": THRESHOLDS, "average linkage": AffinityDetector.CUTS}

    def decode(frames, mats, decoder):
        """``{threshold: each frame's groups}`` of one decoder on affinity matrices."""
        if decoder == "average linkage":
            iu = [np.triu_indices(f.n_people, 1) for f in frames]
            return sweep_cuts(frames, [A[i, j] for A, (i, j) in zip(mats, iu)], grids[decoder])
        sets = [dominant_sets(A) if f.n_people >= 2 else [] for f, A in zip(frames, mats)]
        return {float(thr): [labels_to_groups(f.ids, _labels(f.n_people, groups_from_sets(s, thr)))
                             for f, s in zip(frames, sets)] for thr in grids[decoder]}

    res = []
    for k in range(1, 6):
        t = time.time()
        split = f"cv5-dante-fold{k}"
        p = split_parts(len(ds), split)
        frames = {"val": part_frames(ds, p["val"]), "test": list(ds.frames[p["test"]])}
        trees = AffinityDetector(seed=0).fit(*B._pair_training(data, cp_split=split), cache=cache)
        f1 = {}  # (part, w, decoder, threshold) -> {T: F1}
        for q, part in enumerate(("val", "test")):
            truth = [f.groups for f in frames[part]]
            tmats = [trees.predict(f.xy, f.yaw).extras["affinity"] for f in frames[part]]
            dmats = [np.mean([trained[(k, s)][q][i] for s in range(args.seeds)], axis=0)
                     for i in range(len(frames[part]))]
            for w in WEIGHTS:
                mats = [w * a + (1 - w) * b for a, b in zip(tmats, dmats)]
                for dec in DECODERS:
                    for thr, got in decode(frames[part], mats, dec).items():
                        s = score_both(truth, got)
                        f1[(part, w, dec, thr)] = {T: s[f"T={T}"].f1 for T in ("2/3", "1")}
        tt = [f.groups for f in frames["test"]]
        fold = {"fold": k}
        for T in ("2/3", "1"):
            row = {"trees": score_both(tt, trees.predict_frames(frames["test"], T=T))[f"T={T}"].f1,
                   "dante": score_both(tt, trained[(k, 0)][2][T])[f"T={T}"].f1}
            ds_grid = grids["dominant sets"]  # DANTE's seeds averaged, alone (w = 0), its own decoder
            c = max(ds_grid, key=lambda c_: (round(f1[("val", 0.0, "dominant sets", float(c_))][T], 9), -abs(c_ - 0.5)))
            row["dante_seeds"] = f1[("test", 0.0, "dominant sets", float(c))][T]
            for dec in DECODERS:
                cand = [(w, c) for w in WEIGHTS for c in grids[dec]]
                w, c = max(cand, key=lambda wc: (round(f1[("val", wc[0], dec, float(wc[1]))][T], 9),
                                                  -abs(wc[0] - 0.5), -abs(wc[1] - 0.5)))
                row[dec] = {"w": w, "threshold": float(c), "test": f1[("test", w, dec, float(c))][T],
                            "hindsight": {str(w_): max(f1[("test", w_, dec, float(c_))][T] for c_ in grids[dec])
                                          for w_ in WEIGHTS}}
            fold[T] = row
        res.append(fold)
        print(f"fold {k} ({time.time() - t:.0f} s): " + "; ".join(
            f"T={T} " + ", ".join(f"{dec} w={fold[T][dec]['w']:g} -> {fold[T][dec]['test']:.3f}" for dec in DECODERS)
            + f" (trees {fold[T]['trees']:.3f}, DANTE {fold[T]['dante']:.3f})" for T in ("2/3", "1")), flush=True)

    def mean(get):
        return {T: float(np.mean([get(r[T]) for r in res])) for T in ("2/3", "1")}

    summary = {"DANTE seed 0 alone": mean(lambda r: r["dante"]),
               f"DANTE, {args.seeds} seed(s) averaged, alone": mean(lambda r: r["dante_seeds"]),
               "pair trees alone": mean(lambda r: r["trees"])}
    for dec in DECODERS:
        summary[f"{dec}, w and threshold chosen on validation"] = mean(lambda r, d=dec: r[d]["test"])
    bounds = {dec: {str(w): mean(lambda r, d=dec, w_=str(w): r[d]["hindsight"][w_]) for w in WEIGHTS}
              for dec in DECODERS}
    print(f"\n{args.file}, DANTE's protocol, DANTE averaged over {args.seeds} seed(s); mean of five folds "
          "(F1 T=2/3 / T=1):")
    for label, m in summary.items():
        print(f"  {label:<58}{m['2/3']:.3f} / {m['1']:.3f}")
    print("bound, not a result: the best threshold of each test block in hindsight, for each w "
          "(w = 1: trees alone; 0: DANTE alone)")
    for dec in DECODERS:
        print(f"  {dec:<16}" + "  ".join(f"w={w:g} {bounds[dec][str(w)]['2/3']:.3f} / {bounds[dec][str(w)]['1']:.3f}"
                                         for w in WEIGHTS))
    if args.json:
        Path(args.json).write_text(json.dumps({"file": args.file, "seeds": args.seeds, "folds": res,
                                               "mean": summary, "bounds": bounds}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
