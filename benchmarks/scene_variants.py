"""Which synthetic scenes carry the pair model into a room it never saw?

The synthetic scenes (:mod:`ospace_lib.beyond.scenes`) lift the leave-one-dataset-out
mean more than anything else tried (0.720 / 0.447 without them, 0.805 / 0.549 with 200);
only their number was varied before. This script varies what they show, one
:class:`~ospace_lib.beyond.scenes.SceneConfig` field at a time (200 scenes, the committed
scene seed), and trains the put-forward recipe with them once per room left out, for
each of ``--seeds`` (the trees' seeds): the mean over the four datasets, averaged over the
seeds, is the criterion every training variant is chosen by. The trees' seed alone moves
one seed's mean by up to 0.010 at T=2/3 and 0.015 at T=1 (``feature_transfer.py``), so
the seeds' mean is what is compared.

    python benchmarks/scene_variants.py [--seeds 0 1 2] [--variants NAME ...] [--known-room] [--newroom] [--json out.json]

About 1.5 min a variant for three seeds on the 2-core CPU. Two more checks of the chosen
variants against the committed scenes (seed 0), reported and not used to choose:

* ``--known-room``: the cost in a room the detector knows. Cocktail Party's five folds
  (validation, then test; each T on its own cut, and one detection: T=2/3 on the T=1
  cut) under both protocols and on both files, and the paper's test frames, clean and
  with 0.1 m / 15 degrees and 0.2 m / 30 degrees of noise (the report's five draws).
  A few minutes a variant.
* ``--newroom``: ``make reproduce``'s new-room protocol (zero-shot, label-free, adapted on
  k = 5, 10, 20 frames, beside GCFF tuned on the same frames), its report table printed.
  About 2 min a variant.

Measured on the AMD machine, leave-one-dataset-out zero-shot F1 T=2/3 / T=1, the mean of
seeds 0, 1, 2 (each seed's mean in brackets):

    committed scenes (orientation noise 0.35 rad)   0.799 / 0.546  (0.805/0.549, 0.795/0.538, 0.796/0.553)
    heads cleaner (0.2 rad)                         0.770 / 0.492
    heads 0.45 rad                                  0.801 / 0.557
    heads noisier (0.6 rad)                         0.803 / 0.582
    heads 0.8 rad                                   0.816 / 0.599  (0.816/0.601, 0.810/0.591, 0.820/0.605)
    heads 1.0 rad                                   0.816 / 0.604  (0.812/0.611, 0.825/0.593, 0.809/0.608)
    heads 1.2 rad                                   0.812 / 0.610
    heads 1.5 rad                                   0.814 / 0.601
    positions noisier (0.15 m)                      0.788 / 0.554
    o-spaces more varied (x0.6 to x1.6)             0.784 / 0.538
    more crowded (p 0.8)                            0.788 / 0.552
    more people alone (loners 0-6, walkers 0-4)     0.772 / 0.516
    shorter arcs (0.3 to 1)                         0.789 / 0.529
    more side by side (p 0.4)                       0.779 / 0.529
    no quantised heads (p 0)                        0.791 / 0.534
    more quantised heads (p 0.5)                    0.791 / 0.556
    members placed less evenly (angle jitter 0.5)   0.801 / 0.555
    half 0.35 rad, half 1.0 rad (200 in all)        0.796 / 0.583
    200 at 0.35 rad and 200 at 1.0 rad              0.822 / 0.616  (0.816/0.607, 0.827/0.625, 0.822/0.617)

Only the scenes' orientation noise moves the mean beyond the seeds' spread: the less the
scenes' heads say, the better the model carries over, up to a plateau from 0.8 rad on
(+0.017 / +0.053 to +0.058 over the committed scenes at 0.8 and 1.0 rad, every seed above
every committed seed). By
room (seeds' mean, 1.0 rad against 0.35): Cocktail Party 0.825 / 0.590 against
0.728 / 0.392, Coffee Break Seq2 0.924 / 0.812 against 0.928 / 0.712, Seq1 0.704 / 0.356
against 0.690 / 0.389, SALSA 0.810 / 0.659 against 0.851 / 0.692: Cocktail Party gains
most, SALSA loses.

The checks of 1.0 rad against the committed scenes (seed 0):

* ``--known-room``: Cocktail Party's validation blocks lose 0.002 to 0.017 at T=2/3 and up
  to 0.018 at T=1 (our protocol on the ``.mat``: 0.862 / 0.694 against 0.879 / 0.695;
  DANTE's file and protocol: 0.872 / 0.713 against 0.878 / 0.716, one detection on test
  0.871 / 0.733 against 0.877 / 0.736). The paper's test frames: 0.977 / 0.789 against
  0.977 / 0.812 (the no-regression bar is 0.968 / 0.781); at 0.2 m / 30 degrees
  0.899 / 0.644 against 0.899 / 0.617, the same loss at T=2/3. (0.8 rad gives 0.968 / 0.773
  there, under the bar at T=1.)
* ``--newroom``: zero-shot on the scored frames 0.769 / 0.585 against 0.781 / 0.546 (every
  frame: 0.812 / 0.611 against 0.805 / 0.549), label-free 0.801 / 0.601 against
  0.806 / 0.570, but adapted on k = 5, 10, 20 frames 0.783 / 0.578, 0.770 / 0.579,
  0.774 / 0.594 against 0.772 / 0.574, 0.801 / 0.611, 0.813 / 0.611: once the room's
  labelled frames recalibrate it, the model with the less trusted heads does worse
  (Cocktail Party at k = 10: 0.755 / 0.487 against 0.848 / 0.603). The k = 10 target stays at
  6 of 8 cells (Seq2 at T=1 now met, Seq1 at T=1 now missed).

The mixtures do the same (``--newroom``, seed 0): 400 scenes, 200 at each noise, give
zero-shot 0.816 / 0.607 on every frame but adapted on k = 10 frames 0.769 / 0.575 (the k = 10
target at 5 of 8 cells); half and half, 0.787 / 0.584 and 0.749 / 0.561.

Nor do the other adaptations of ``newroom_bounds.py`` (section 2, with
``--scene-orientation-noise 1.0``) recover it at k = 10: the leave-one-frame-out choice
0.771 / 0.579, twenty more trees 0.756 / 0.554, the tuned GCFF column 0.769 / 0.583. Its
section 1 says where: on Cocktail Party the best cut of the scored frames would give
0.845 / 0.631 after adapting on 10 frames, but the cut those 10 frames choose gives
0.755 / 0.487. Why: on those 10 frames the 1.0 rad detector's F1 is flat from cut 0.4 to
0.7 (0.95 / 0.70), the per-room calibration gains about one group on them and puts the
best cut at the plateau's far end (0.97 / 0.72 at 0.7), and on the scored frames 0.7 gives
0.75 / 0.50 against 0.84 / 0.63 at 0.3. Ten frames of six people cannot tell those cuts
apart: the committed detector's curve on them is as flat (0.95 / 0.75 from 0.2 to 0.4), and
the cut that scores best on them (0.15, 0.97 / 0.77) happens to suit the later frames.

Nor is the ranking of pairs any better: with each room's best cut of the scored frames in
hindsight (``newroom_bounds.py`` section 1, zero-shot) the committed scenes give a mean of
0.823 / 0.632 and the 1.0 rad scenes 0.809 / 0.630. The noisy heads move where the trained
cut falls in each room, closer to Cocktail Party's and Seq2's best cut, not how well the
probabilities order the pairs: a calibration in disguise, which is what adapting a
detector on a room's frames redoes anyway. One thing it does change: after adapting on
10 frames, the best cut in hindsight of the 1.0 rad detector is at least GCFF tuned on the
same 10 frames in all eight cells (Seq1 0.650 / 0.381 against 0.645 / 0.338, Seq2
0.920 / 0.837 against 0.868 / 0.781), where the committed detector's is not in two (Seq1
0.644 at T=2/3, Seq2 0.773 at T=1). With it the k = 10 target is a matter of choosing the
cut from the 10 frames, which ``adapt`` does not do well enough (Seq1: 0.608 / 0.326).

So the scenes' orientation noise trades the adapted detector for the zero-shot one. By the
leave-one-dataset-out mean alone it would be chosen; with the adaptation it loses, and
the committed recipe keeps 0.35 rad until a variant wins both.
"""

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def variants() -> dict:
    """``{name: SceneConfig field changes}``; the first is the committed configuration."""
    return {
        "committed scenes": {},
        "heads noisier (orientation 0.6 rad)": {"orientation_noise": 0.6},
        "heads cleaner (orientation 0.2 rad)": {"orientation_noise": 0.2},
        "heads 0.45 rad": {"orientation_noise": 0.45},
        "heads 0.8 rad": {"orientation_noise": 0.8},
        "heads 1.0 rad": {"orientation_noise": 1.0},
        "heads 1.2 rad": {"orientation_noise": 1.2},
        "heads 1.5 rad": {"orientation_noise": 1.5},
        "positions noisier (0.15 m)": {"position_noise": 0.15},
        "o-spaces more varied (x0.6 to x1.6)": {"radius_spread": (0.6, 1.6)},
        "more crowded (p 0.8)": {"p_crowded": 0.8},
        "more people alone (loners 0-6, walkers 0-4)": {"loners": (0, 6), "walkers": (0, 4)},
        "shorter arcs (0.3 to 1)": {"arc": (0.3, 1.0)},
        "more side by side (p 0.4)": {"p_side_by_side": 0.4},
        "no quantised heads (p 0)": {"p_quantised": 0.0},
        "more quantised heads (p 0.5)": {"p_quantised": 0.5},
        "members placed less evenly (angle jitter 0.5)": {"angle_jitter": 0.5},
        # mixtures: a list of field changes, the scenes split evenly between them (seeds 1, 2, ...)
        "half 0.35 rad, half 1.0 rad": [{}, {"orientation_noise": 1.0}],
        "200 at 0.35 rad and 200 at 1.0 rad": [{}, {"orientation_noise": 1.0}, "double"],
    }


def draw_scenes(changes) -> list:
    """The scenes of a variant: :data:`~ospace_lib.experiments.beyond.SYNTHETIC_SCENES` scenes
    of one configuration (a dict of field changes), or a mixture (a list of them, split evenly,
    the i-th drawn with seed ``SCENES_SEED + i``; ``"double"`` in the list: that many of each)."""
    from ospace_lib.beyond.scenes import SceneConfig
    from ospace_lib.experiments import beyond as B

    if isinstance(changes, dict):
        return B._scenes(B.SYNTHETIC_SCENES, replace(SceneConfig(), **changes))
    parts = [c for c in changes if isinstance(c, dict)]
    n = B.SYNTHETIC_SCENES if "double" in changes else B.SYNTHETIC_SCENES // len(parts)
    return [f for i, c in enumerate(parts)
            for f in B._scenes(n, replace(SceneConfig(), **c), seed=B.SCENES_SEED + i)]


def main():
    import numpy as np

    from _folds import lodo_scores
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="the trees' seeds")
    ap.add_argument("--variants", nargs="+", default=None, help="names of the variants to run (default all)")
    ap.add_argument("--known-room", action="store_true", help="also the folds and the paper's test frames")
    ap.add_argument("--newroom", action="store_true", help="also the new-room protocol's table")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    unknown = sorted(set(args.variants or ()) - set(variants()))
    if unknown:
        ap.error(f"unknown variant(s) {unknown}; choose from {list(variants())}")
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cache = FeatureCache()
    rows = []
    print(f"{'scenes':<46}{'LODO mean over seeds':>22}   each seed; per dataset (seeds' mean)")
    for name, changes in variants().items():
        if args.variants and name not in args.variants:
            continue
        t0 = time.time()
        scenes = draw_scenes(changes)

        def fit_one(kept, seed, scenes=scenes):
            tr, va = B._pooled(data, kept)
            det = AffinityDetector(seed=seed).fit(tr + scenes, va, cache=cache)   # cuts tuned on va
            return (lambda frames: det.frame_probabilities(frames, cache)), det.thresholds_

        # one seed at a time (lodo_scores would average the F1 of a fit's models), to print the spread
        per_seed = [lodo_scores(data, lambda kept, seed=seed: [fit_one(kept, seed)]) for seed in args.seeds]
        mean_by_set = {n: np.mean([s[n] for s in per_seed], axis=0).tolist() for n in per_seed[0]}
        means = [np.mean(list(s.values()), axis=0) for s in per_seed]
        mean = np.mean(means, axis=0)
        rows.append({"variant": name, "changes": changes,
                     "seeds": args.seeds, "lodo_zero_shot": mean.tolist(),
                     "per_seed": [m.tolist() for m in means], "per_dataset": mean_by_set,
                     "seconds": time.time() - t0})
        print(f"{name:<46}{mean[0]:>13.3f} / {mean[1]:.3f}   "
              + ", ".join(f"{m[0]:.3f}/{m[1]:.3f}" for m in means) + ";  "
              + " ".join(f"{v[0]:.3f}/{v[1]:.3f}" for v in mean_by_set.values()), flush=True)
    chosen = {name: changes for name, changes in variants().items()
              if name == "committed scenes" or not args.variants or name in args.variants}
    scenes = {name: draw_scenes(changes) for name, changes in chosen.items()}
    extra = {}
    if args.known_room:
        extra["known_room"] = known_room(data, scenes, cache)
    if args.newroom:
        extra["newroom"] = newroom(data, scenes, cache)
    if args.json:
        Path(args.json).write_text(json.dumps({"lodo": rows, **extra}, indent=1))
    return 0


def known_room(data, scenes, cache) -> dict:
    """Cocktail Party's folds and the paper's test frames, each variant's scenes in training."""
    import numpy as np

    from _folds import fold_data, fold_scores
    from ospace_lib.beyond.affinity import AffinityDetector
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.robustness import perturbed_sets
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.metrics import score_both

    out = {}
    fmt = lambda m: f"{m[0]:.3f} / {m[1]:.3f} (one detection {m[2]:.3f})"  # noqa: E731
    for file in ("CocktailParty", "dsutils/CocktailParty"):
        _, ds, fdata = fold_data(file)
        for proto in ("cv5", "cv5-dante"):
            def fit(split):
                tr, va = B._pooled(fdata, cp_split=split)
                return {name: AffinityDetector().fit(tr + sc, va, cache=cache) for name, sc in scenes.items()}

            rows = fold_scores(ds, proto, fit, cache)
            print(f"\n{file}, protocol {proto}: mean of five folds, F1 T=2/3 / T=1")
            for name, r in rows.items():
                out[f"{file} {proto} {name}"] = r
                print(f"  {name:<40} validation {fmt(r['validation'])}   test {fmt(r['test'])}", flush=True)
    cp = data["CocktailParty"]
    test = list(cp.frames[split_parts(len(cp), "seq80")["test"]])
    conditions = ((0.0, 0, 0.0), (0.1, 15, 0.0), (0.2, 30, 0.0))
    draws = perturbed_sets(test, draws=5, seed=0)
    tr, va = B._pooled(data)
    print("\nthe paper's test frames (seq80), F1 T=2/3 / T=1: clean; 0.1 m / 15 deg; 0.2 m / 30 deg (5 draws)")
    for name, sc in scenes.items():
        det = AffinityDetector(seed=0).fit(tr + sc, va, cache=cache)
        got = [np.mean([[score_both([f.groups for f in d], det.predict_frames(d, T=T))[f"T={T}"].f1
                         for T in ("2/3", "1")] for d in draws[c]], axis=0) for c in conditions]
        out[f"paper test {name}"] = [g.tolist() for g in got]
        print(f"  {name:<40} " + "   ".join(f"{g[0]:.3f} / {g[1]:.3f}" for g in got), flush=True)
    return out


def newroom(data, scenes, cache) -> dict:
    """``make reproduce``'s new-room protocol with each variant's scenes (seed 0)."""
    import tempfile

    from _folds import lodo_detectors
    from ospace_lib.experiments.newroom import newroom_markdown, newroom_runs
    from ospace_lib.experiments.reproduce import _Entries
    from ospace_lib.results import find

    out = {}
    for name, sc in scenes.items():
        lodo = lodo_detectors(data, cache, scenes=sc)
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            (root / "preds").mkdir()
            entries = newroom_runs(root, _Entries(root), lodo, data, cache)
        for e in entries:
            e.pop("pred_file", None)
        out[name] = entries
        print(f"\n## {name}\n")
        print("\n".join(newroom_markdown(entries, find)), flush=True)
    return out


if __name__ == "__main__":
    sys.exit(main())
