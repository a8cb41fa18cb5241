"""DANTE's affinity as a pair feature of the trees (stacking), on DANTE's file and protocol.

Blending DANTE's affinity with the trees' probabilities (``dante_ensemble.py``) gives one
weight to DANTE everywhere. Here the trees read DANTE's affinity of the pair as one more
feature, beside GCFF's co-memberships and the geometry, so they can learn where to trust
it. For each fold of ``cv5-dante`` on the DS_utils file:

* DANTE (seed 0, default hyper-parameters, the epoch kept by validation F1 at T=1) is
  trained on the fold's Cocktail Party training frames, and its affinities feed every
  frame the trees see except those training frames: the fold's validation and test
  frames, every other dataset's frames and the synthetic scenes;
* the Cocktail Party training frames get cross-fitted affinities instead: DANTE trained on
  one half of them (in time order) scores the other half, and the other way round, so
  that the trees never learn from affinities of frames DANTE was trained on;
* the trees are the put-forward recipe (every dataset, the 200 scenes), with and without
  the extra column, each T's cut tuned on the pooled validation frames as in ``reproduce``.

Printed: F1 on each fold's Cocktail Party validation and test frames, each T on its own
cut and, as DANTE's authors score, both T on the cut tuned for T=1. ``--relative`` adds
two more columns: the pair's affinity minus the larger of i's and j's best affinity to
anyone else, and the smaller of those two.

    python benchmarks/dante_stacked.py [--relative] [--workers 2]

Not a test: about eight minutes on the 2-core CPU (fifteen DANTE trainings, two at a time,
then ten tree fits).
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

FILE = "dsutils/CocktailParty"


def dante_affinities(k: int, held: int | None) -> dict:
    """Train DANTE on fold ``k``'s training frames (all of them, or without half ``held``)
    and return ``{(dataset, frame index): affinities in triu order}``: for ``held=None``
    every frame of every dataset and the scenes, otherwise the held-out half only (a
    module-level function, for the spawned workers)."""
    from ospace_lib.baselines.dante import DanteDetector
    from ospace_lib.beyond.scenes import make_scenes
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts

    t = time.time()
    ds = load_dataset(FILE)
    p = split_parts(len(ds), f"cv5-dante-fold{k}")
    rows = part_frames(range(len(ds)), p["train"])   # the training frames' indices
    first = {i: r < len(rows) // 2 for r, i in enumerate(rows)}
    fit_on = rows if held is None else [i for i in rows if first[i] != (held == 0)]
    det = DanteDetector(seed=0).fit([ds.frames[i] for i in fit_on], part_frames(ds, p["val"]))

    def upper(f):
        if f.n_people < 2:
            return np.zeros(0)
        return det.affinity(f.xy, f.yaw)[np.triu_indices(f.n_people, 1)]

    if held is not None:
        out = {(FILE, i): upper(ds.frames[i]) for i in rows if first[i] == (held == 0)}
    else:
        out = {(FILE, i): upper(f) for i, f in enumerate(ds.frames)}
        for name in B.ALL_DATASETS:
            if name != "CocktailParty":
                out.update({(name, i): upper(f) for i, f in enumerate(load_dataset(name).frames)})
        out.update({("scenes", i): upper(f) for i, f in enumerate(make_scenes(B.SYNTHETIC_SCENES, seed=B.SCENES_SEED))})
    print(f"  DANTE fold {k}, {'all training frames' if held is None else f'without half {held}'}: "
          f"{time.time() - t:.0f} s", file=sys.stderr, flush=True)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--relative", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    jobs = [(k, h) for k in range(1, 6) for h in (None, 0, 1)]
    with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        aff = dict(zip(jobs, pool.map(dante_affinities, *zip(*jobs))))

    from _folds import fold_data

    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    data, ds, with_file = fold_data(FILE)
    scenes = B._scenes()
    column = {}   # id(frame) -> DANTE's affinities of its pairs, for the fold being run

    class Stacked(AffinityDetector):
        def _features(self, frame, cache=None):
            X = super()._features(frame, cache)
            a = column[id(frame)]
            extra = [a]
            if args.relative:
                P = frame.n_people
                A = np.zeros((P, P))
                i, j = np.triu_indices(P, 1)
                A[i, j] = A[j, i] = a
                np.fill_diagonal(A, -np.inf)
                best = np.zeros((len(a), 2))
                for r, (u, v) in enumerate(zip(i, j)):
                    others = [m for m in range(P) if m not in (u, v)]
                    best[r] = (A[u, others].max(), A[v, others].max()) if others else (0.0, 0.0)
                extra += [a - best.max(axis=1), best.min(axis=1)]
            return np.hstack([X, np.column_stack(extra)])

    def f1(det, frames, T, cut_T, cache):
        probs = det.frame_probabilities(frames, cache)
        return score_both([f.groups for f in frames],
                          det.predict_frames(frames, T=cut_T, probabilities=probs))[f"T={T}"].f1

    cache = FeatureCache()
    table = {"the trees (put forward)": [], "+ DANTE's affinity" + (" and relative columns" if args.relative else ""): []}
    for k in range(1, 6):
        column.clear()
        for name in B.ALL_DATASETS:
            frames = ds.frames if name == "CocktailParty" else data[name].frames
            column.update({id(f): aff[(k, None)][(FILE if name == "CocktailParty" else name, i)]
                           for i, f in enumerate(frames)})
        column.update({id(f): aff[(k, None)][("scenes", i)] for i, f in enumerate(scenes)})
        for held in (0, 1):   # the cross-fitted affinities of Cocktail Party's training frames
            column.update({id(ds.frames[i]): v for (_, i), v in aff[(k, held)].items()})
        split = f"cv5-dante-fold{k}"
        p = split_parts(len(ds), split)
        val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
        tr, va = B._pair_training(with_file, cp_split=split)
        for (label, rows), cls in zip(table.items(), (AffinityDetector, Stacked)):
            det = cls(seed=0).fit(tr, va, cache=cache)
            rows.append([f1(det, fr, T, cut, cache) for fr in (val, test) for T, cut in
                         (("2/3", "2/3"), ("1", "1"), ("2/3", "1"))])
    print(f"\n{FILE}, DANTE's protocol, seed 0; mean of five folds, F1 T=2/3 / T=1 "
          "(one cut: both T on the cut tuned for T=1)\n")
    print("| trees | validation | validation, one cut | test | test, one cut |")
    print("|---|---|---|---|---|")
    for label, rows in table.items():
        m = np.mean(rows, axis=0)
        print(f"| {label} | {m[0]:.3f} / {m[1]:.3f} | {m[2]:.3f} / {m[1]:.3f} | {m[3]:.3f} / {m[4]:.3f} | "
              f"{m[5]:.3f} / {m[4]:.3f} |")
    print("\nper fold, test, each T on its own cut:")
    for label, rows in table.items():
        print(f"  {label}: " + ", ".join(f"{r[3]:.3f} / {r[4]:.3f}" for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
