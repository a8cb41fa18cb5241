"""Does the scene's own scale carry the pair model into a room it never saw?

The rooms differ in how far apart people stand: the median distance from a person to
their nearest neighbour is 0.71 m in Cocktail Party, 0.88 and 0.79 m in Coffee Break's two
sequences and 0.63 m in SALSA. GCFF's strides and the pair features are in metres, so a
room whose people stand wider apart than the training rooms' could be read as a room of
looser groups. Two questions, each on the leave-one-dataset-out protocol (the put-forward
recipe trained without the room, Coffee Break's sequences left out together, every frame
of the room scored zero-shot; SALSA's frames every ``--salsa-step``-th):

1. **Scale in hindsight** (``--sweep``): the left-out room's positions multiplied by
   ``s`` (0.7 to 1.4), scored at the detector's own cuts and at the best cut in
   hindsight. A bound, not a result: ``s`` is chosen by the room's labels.
2. **A label-free rule:** every frame, in training and in the room left out, rescaled so
   that its median nearest-neighbour distance is ``--reference`` metres, either with one
   factor for each room (its frames' median; a training room's training and validation
   parts each take their own, and each synthetic scene is its own room) or with a factor
   for each frame. The left-out room's factor reads only its unlabelled positions. Reported as the leave-one-dataset-out mean beside the put-forward
   detector's, the criterion every training variant is chosen by.

    python benchmarks/room_scale.py [--sweep] [--salsa-step 1] [--reference 0.7] [--json out.json]

About 1.5 min for the rules on the 2-core CPU (the rescaled frames' GCFF features are
computed anew), a few minutes more for the sweep with ``--salsa-step 4``.

Measured on the AMD machine, F1 T=2/3 / T=1, leave-one-dataset-out mean (every frame):

    put forward                       0.805 / 0.549
    rescaled, one factor a room       0.754 / 0.481
    rescaled, one factor a frame      0.757 / 0.490

Evening out the distances to neighbours loses in the mean at both T, and in every room at
T=2/3. The
sweep (``--sweep --salsa-step 4``) says why: at the detector's own cuts Cocktail Party
wants s = 0.7 to 0.9 (0.818-0.828 / 0.484-0.551, against 0.763 / 0.394 at s = 1),
Coffee Break Seq1 s = 1.25 to 1.4 (0.700 / 0.459, 0.665 / 0.470, against 0.682 / 0.403),
Seq2 s = 1 and SALSA s = 0.8 (0.909 / 0.786 against 0.905 / 0.753). Cocktail Party, whose
people stand closer than Seq1's, wants to shrink, and Seq1, whose people stand widest
apart, wants to grow: the opposite of what a rule that evens out the distances does. The
best s for each room and T, chosen in hindsight, lifts the mean at the own cuts from
0.819 / 0.564 to 0.841 / 0.629 (SALSA every 4th frame), less than re-cutting alone does
(the best cut at s = 1: 0.854 / 0.666); with the best cut too it gives 0.864 / 0.668. So
the scale is a calibration of the same kind as the cut, not a second one, and the
neighbours' distances do not say which way to turn it.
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

SCALES = (0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.4)


def median_nn(frame) -> float:
    """Median over the frame's people of the distance to their nearest neighbour (NaN
    for a frame of fewer than two people)."""
    import numpy as np

    if frame.n_people < 2:
        return float("nan")
    d = np.linalg.norm(frame.xy[:, None] - frame.xy[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def rescaled(frames, reference: float, per: str) -> list:
    """``frames`` with positions scaled so that the median nearest-neighbour distance is
    ``reference``: one factor for all of them (``per="room"``; the caller passes a room's
    training and validation parts separately, so each part has its own) or one a frame."""
    import numpy as np

    nn = np.array([median_nn(f) for f in frames])
    if per == "room":
        nn[:] = np.nanmedian(nn) if np.isfinite(nn).any() else np.nan
    s = np.where(np.isfinite(nn), reference / np.where(np.isfinite(nn), nn, 1.0), 1.0)
    return [f.replace(xy=f.xy * k, check_units=False) for f, k in zip(frames, s)]


def main():
    import numpy as np

    from _folds import lodo_scores
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--sweep", action="store_true", help="also the scale-in-hindsight bound")
    ap.add_argument("--salsa-step", type=int, default=1, help="score every n-th SALSA frame")
    ap.add_argument("--reference", type=float, default=0.7, help="median nearest-neighbour distance, m")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cache = FeatureCache()
    cuts = sorted(set(AffinityDetector.CUTS))
    out = {"reference": args.reference, "salsa_step": args.salsa_step}

    # the rooms as scored: every frame, SALSA's every --salsa-step-th
    scored = {n: replace(ds, frames=list(ds.frames)[::args.salsa_step]) if n == "SALSA" else ds
              for n, ds in data.items()}

    def f1(truth, groups, T):
        return score_both(truth, groups)[f"T={T}"].f1

    # the put-forward recipe, and (2) the same with every room rescaled
    rules = {"put forward": None, "rescaled, one factor a room": "room", "rescaled, one factor a frame": "frame"}
    rows, put_forward = {}, {}    # put_forward: each room's detector trained without it, for --sweep
    print(f"{'rule':<32}{'LODO zero-shot mean':>22}   per dataset (T=2/3 / T=1)")
    for name, per in rules.items():
        t0 = time.time()

        def fit(kept, per=per):
            tr, va = B._pair_training(data, kept)
            if per is not None:
                tr, va = [], []
                for n in kept:
                    a, b = B._parts(data[n], "seq80")
                    tr, va = tr + rescaled(a, args.reference, per), va + rescaled(b, args.reference, per)
                tr = tr + rescaled(B._scenes(), args.reference, "frame")
            det = AffinityDetector(seed=0).fit(tr, va, cache=cache)
            if per is None:
                put_forward.update({n: det for n in B.ALL_DATASETS if n not in kept})
            # the room left out rescaled from its own unlabelled positions, as in training
            prob = lambda frames: det.frame_probabilities(  # noqa: E731
                frames if per is None else rescaled(frames, args.reference, per), cache)
            return [(prob, det.thresholds_)]

        res = lodo_scores(scored, fit)
        mean = np.mean(list(res.values()), axis=0)
        rows[name] = {"lodo_zero_shot": mean.tolist(), "per_dataset": res, "seconds": time.time() - t0}
        print(f"{name:<32}{mean[0]:>13.3f} / {mean[1]:.3f}   "
              + " ".join(f"{v[0]:.3f}/{v[1]:.3f}" for v in res.values()), flush=True)
    out["rules"] = rows

    if args.sweep:
        print("\nscale in hindsight: s, own cuts, best cut (T=2/3 / T=1)")
        sweep = {}
        for n, det in put_forward.items():
            frames = list(scored[n].frames)
            truth = [f.groups for f in frames]
            for s in SCALES:
                fr = [f.replace(xy=f.xy * s, check_units=False) for f in frames]
                p = det.frame_probabilities(fr)
                g = sweep_cuts(fr, p, cuts)
                best = [max(f1(truth, g[c], T) for c in cuts) for T in ("2/3", "1")]
                own = [f1(truth, g[det.thresholds_[T]], T) for T in ("2/3", "1")]
                sweep.setdefault(n, []).append({"s": s, "own_cuts": own, "best_cut": best})
                print(f"  {n:<18} s={s:.2f}  {own[0]:.3f} / {own[1]:.3f}   {best[0]:.3f} / {best[1]:.3f}", flush=True)
        for key in ("own_cuts", "best_cut"):
            at1 = np.mean([[r[key] for r in v if r["s"] == 1.0][0] for v in sweep.values()], axis=0)
            best = np.mean([np.max([r[key] for r in v], axis=0) for v in sweep.values()], axis=0)
            print(f"mean of the rooms, {key.replace('_', ' ')}: s = 1 {at1[0]:.3f} / {at1[1]:.3f}, "
                  f"best s for each room and T {best[0]:.3f} / {best[1]:.3f}")
        out["sweep"] = sweep
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
