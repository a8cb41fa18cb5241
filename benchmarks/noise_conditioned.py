"""A pair model told how noisy the tracker is: the noise level as a pair feature.

Training on noisy copies of the frames (``newroom_variants.py``'s ``+noisy`` variants)
lowered the clean score, because one model had to serve clean and noisy frames with the
same probabilities. Here each pair row also carries its frame's noise level (position
sigma in metres, orientation sigma in radians): 0 for the real frames and the synthetic
scenes, the level drawn for each noisy copy of the real training frames. The trees can
then learn where noise moves the evidence, and at prediction time the level is given (a
robot knows its tracker's error roughly). The cuts are tuned on the clean validation
frames, at level 0, as the committed detector's are.

Scored on Cocktail Party's paper test frames and, to judge it, on its validation frames,
each perturbed as ``reproduce``'s robustness section does (five seeded draws a condition;
the test draws are the report's): the put-forward recipe retrained here (``base``), the
conditioned model given the true level, and the conditioned model told level 0 (a user
who does not set it). ``--lodo`` adds the leave-one-dataset-out zero-shot mean at level 0,
the criterion that chose the committed recipe.

    python benchmarks/noise_conditioned.py [--levels 0.1/15,0.2/30,0.3/45] [--copies 1] [--lodo] [--hindsight]

About two minutes on the 2-core CPU (four more with ``--lodo``). ``--hindsight`` adds, under
each noisy condition, the best single cut for all five draws together, chosen knowing the
truth (a bound, not a result).

Trained on the report's own noise alone, as much of it as helps a tree
(``--levels 0.2/30 --copies 8 --hindsight``: eight noisy copies of every real training
frame at 0.2 m / 30°; four minutes on the AMD machine), F1 T=2/3 / T=1 on the report's test
draws at 0.2 m / 30°:

    base (the put-forward recipe)            0.899 / 0.617    best one cut 0.911 / 0.661
    trained on that noise, told the level    0.892 / 0.637    best one cut 0.916 / 0.659
    trained on that noise, told 0            0.898 / 0.656    best one cut 0.913 / 0.670

Clean it keeps 0.977 / 0.805. Even with its best cut in hindsight the model trained on the
test's own noise loses 0.061 at T=2/3, where the target allows 0.05.
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CONDITIONS = ((0.0, 0, 0.0), (0.1, 15, 0.0), (0.2, 30, 0.0), (0.3, 45, 0.0))
#: The cuts that ``--hindsight`` searches (``newroom_bounds.py``'s grid, finer than the detector's).
CUTS = tuple(round(0.05 + 0.025 * i, 3) for i in range(37))


def main():
    import numpy as np

    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.beyond.scenes import perturb_frame
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.robustness import perturbed_sets
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", default="0.1/15,0.2/30,0.3/45",
                    help="noise levels of the training copies, sigma m / sigma degrees")
    ap.add_argument("--copies", type=int, default=1, help="noisy copies of each real training frame a level")
    ap.add_argument("--lodo", action="store_true")
    ap.add_argument("--hindsight", action="store_true",
                    help="also the best single cut for all five draws of a condition, in hindsight (a bound)")
    args = ap.parse_args()
    levels = [tuple(float(v) for v in x.split("/")) for x in args.levels.split(",")]

    level_of = {}   # id(frame) -> (sigma m, sigma rad); frames are kept alive by `alive`
    alive = []

    def tag(frames, s, deg):
        for f in frames:
            level_of[id(f)] = (s, np.radians(deg))
            alive.append(f)
        return frames

    class NoiseConditioned(AffinityDetector):
        def _features(self, frame, cache=None):
            X = super()._features(frame, cache)
            s, a = level_of.get(id(frame), (0.0, 0.0))
            return np.hstack([X, np.full((len(X), 1), s), np.full((len(X), 1), a)])

    def training(data, names):
        tr, va = B._pair_training(data, names)
        real = B._pooled(data, names)[0]
        rng = np.random.default_rng(2)
        for s, deg in levels:
            for _ in range(args.copies):
                tr = tr + tag([perturb_frame(f, rng, s, np.radians(deg)) for f in real], s, deg)
        return tr, va

    def f1s(det, frames):
        probs = det.frame_probabilities(frames, cache)
        return np.array([score_both([f.groups for f in frames], det.predict_frames(frames, T=T, probabilities=probs))
                         [f"T={T}"].f1 for T in ("2/3", "1")])

    def best_cut(det, draws):
        """The best single cut for all the draws together, each T: the mean over draws of
        F1 at each cut of the grid, maximised over the grid."""
        table = []
        for fr in draws:
            cut_groups = sweep_cuts(fr, det.frame_probabilities(fr, cache), CUTS)
            table.append([[score_both([f.groups for f in fr], g)[f"T={T}"].f1 for T in ("2/3", "1")]
                          for g in cut_groups.values()])
        return np.max(np.mean(table, axis=0), axis=0)

    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cp = data["CocktailParty"]
    parts = split_parts(len(cp), "seq80")
    cache = FeatureCache()
    base = AffinityDetector(seed=0).fit(*B._pair_training(data, B.ALL_DATASETS), cache=cache)
    cond = NoiseConditioned(seed=0).fit(*training(data, B.ALL_DATASETS), cache=cache)
    print(f"training levels {args.levels}, {args.copies} cop{'y' if args.copies == 1 else 'ies'} each; "
          f"cuts: base {base.thresholds_}, conditioned {cond.thresholds_}")
    print(f"{'frames':<6}{'sigma m / deg':>15}{'base':>16}{'told the level':>18}{'told 0':>16}")
    for part, seed in (("test", 0), ("val", 1)):
        # all of the report's conditions are drawn, so that each keeps its seeds (and the
        # test draws are the report's); four of them are scored
        every = perturbed_sets(list(cp.frames[parts[part]]), draws=5, seed=seed)
        for s, deg, drop in CONDITIONS:
            draws = every[(s, deg, drop)]
            for fr in draws:
                tag(fr, s, deg)
            told = np.mean([f1s(cond, fr) for fr in draws], axis=0)
            for fr in draws:
                tag(fr, 0.0, 0)
            zero = np.mean([f1s(cond, fr) for fr in draws], axis=0)
            plain = np.mean([f1s(base, fr) for fr in draws], axis=0)
            print(f"{part:<6}{f'{s:g} / {deg:g}':>15}" + "".join(f"{a:>10.3f} / {b:.3f}" for a, b in (plain, told, zero)),
                  flush=True)
            if args.hindsight and s > 0:
                for fr in draws:
                    tag(fr, s, deg)
                told_best = best_cut(cond, draws)
                for fr in draws:
                    tag(fr, 0.0, 0)
                print(f"{'':<6}{'best one cut':>15}" + "".join(f"{a:>10.3f} / {b:.3f}" for a, b in
                                                            (best_cut(base, draws), told_best, best_cut(cond, draws))),
                      flush=True)
    if args.lodo:
        rows = {"base": [], "conditioned, level 0": []}
        for left, names in B.LODO.items():
            kept = [n for n in B.ALL_DATASETS if n not in names]
            dets = {"base": AffinityDetector(seed=0).fit(*B._pair_training(data, kept), cache=cache),
                    "conditioned, level 0": NoiseConditioned(seed=0).fit(*training(data, kept), cache=cache)}
            for label, d in dets.items():
                rows[label] += [f1s(d, list(data[n].frames)) for n in names]
        for label, f in rows.items():
            m = np.mean(f, axis=0)
            print(f"leave one dataset out, zero-shot mean, {label}: {m[0]:.3f} / {m[1]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
