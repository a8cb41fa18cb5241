"""DANTE with GCFF's co-memberships in its dyad rows: does the trees' main feature help it?

The pair trees read, for each pair, whether GCFF puts the two people together under each
of six settings (:data:`ospace_lib.beyond.affinity.GCFF_GRID`); DANTE reads only
positions and orientations. Here each of DANTE's two dyad rows (``x, y, cos, sin`` of
person i, then of j) also carries those six co-memberships, and the context rows carry
zeros in their place, so the rest of the network, the training and dominant sets are
DANTE's as they are. Both networks, plain and with the co-memberships, are trained (seed 0,
default hyper-parameters) on Cocktail Party alone under DANTE's protocol on the DS_utils
file (``cv5-dante``: validation the frames on each side of the test block), and scored on
the validation and test frames of each fold.

This is an experiment, not a library option: the variant is built by swapping the
module's pair features inside the worker process that trains it (:func:`with_gcff`);
the library's DANTE is untouched.

    python benchmarks/dante_gcff.py [--workers 2]

Not a test: about five minutes on the 2-core CPU (ten trainings, two at a time).
"""

import argparse
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

TS = ("2/3", "1")


def with_gcff():
    """Swap ``ospace_lib.baselines.dante``'s pair features for ones whose dyad rows end
    with the pair's GCFF co-memberships (this process only; the mirror leaves them as
    they are)."""
    from ospace_lib.baselines import dante as D
    from ospace_lib.beyond import affinity as AF

    plain = D.pair_features
    n_g = len(AF.GCFF_GRID)
    width = len(D.FEATURES) + n_g

    def pair_features(xy, yaw, *, validate=True):
        dyad, ctx, i, j = plain(xy, yaw, validate=validate)
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        P = len(xy)
        if not len(i):
            return np.zeros((0, 2, width)), np.zeros((0, max(P - 2, 0), width)), i, j
        X = AF.pair_features(xy, np.asarray(yaw, dtype=float).reshape(-1))[0]   # the trees' grid and iterations
        M = np.zeros((P, P, n_g))
        a, b = np.triu_indices(P, 1)
        M[a, b] = M[b, a] = X[:, -n_g:]                 # triu order -> every ordered pair
        g = np.repeat(M[i, j][:, None, :], 2, axis=1)
        return (np.concatenate([dyad, g], axis=2),
                np.concatenate([ctx, np.zeros(ctx.shape[:2] + (n_g,))], axis=2), i, j)

    D.pair_features = pair_features    # _Examples packs rows as wide as these
    D.FEATURES = tuple(D.FEATURES) + tuple(f"gcff{k}" for k in range(n_g))


def run_fold(k: int, gcff: bool) -> dict:
    """Train DANTE (plain or with the co-memberships) on fold ``k``; F1 on its validation
    and test frames (a module-level function, for the spawned workers)."""
    if gcff:
        with_gcff()
    from ospace_lib import load_dataset
    from ospace_lib.baselines.dante import DanteDetector
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    t = time.time()
    ds = load_dataset("dsutils/CocktailParty")
    p = split_parts(len(ds), f"cv5-dante-fold{k}")
    val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
    det = DanteDetector(seed=0).fit(part_frames(ds, p["train"]), val)
    tt = [f.groups for f in test]
    out = {"val": {T: det.history["val_f1_tuned"][T] for T in TS},
           "test": {T: score_both(tt, det.predict_frames(test, T=T))[f"T={T}"].f1 for T in TS}}
    print(f"  {'with GCFF' if gcff else 'plain'} fold {k}: test {out['test']['2/3']:.3f} / {out['test']['1']:.3f}, "
          f"{time.time() - t:.0f} s", file=sys.stderr, flush=True)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    jobs = [(k, g) for g in (False, True) for k in range(1, 6)]
    # a fresh process for every training: the swap must not reach a plain run
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.workers, mp_context=ctx, max_tasks_per_child=1) as pool:
        res = dict(zip(jobs, pool.map(run_fold, *zip(*jobs))))
    print("DS_utils Cocktail Party, DANTE's protocol, seed 0; F1 T=2/3 / T=1\n")
    print("| DANTE | " + " | ".join(f"fold {k} test" for k in range(1, 6)) + " | test mean | validation mean |")
    print("|---|" + "---|" * 7)
    for g, label in ((False, "plain (as reproduce trains it)"), (True, "+ GCFF co-memberships")):
        rows = [res[(k, g)] for k in range(1, 6)]
        cell = lambda d: f"{d['2/3']:.3f} / {d['1']:.3f}"  # noqa: E731
        mean = lambda part: {T: float(np.mean([r[part][T] for r in rows])) for T in TS}  # noqa: E731
        print(f"| {label} | " + " | ".join(cell(r["test"]) for r in rows)
              + f" | {cell(mean('test'))} | {cell(mean('val'))} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
