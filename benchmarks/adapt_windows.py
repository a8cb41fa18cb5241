"""Is the k = 10 miss of the new-room protocol bad luck of its first ten frames, or real?

The protocol adapts each left-out room on its first k labelled frames and scores the frames
after the first 20 (:mod:`ospace_lib.experiments.newroom`). Against GCFF tuned on the same k
frames, ``det.adapt`` falls short in two of the eight (dataset, T) cells at k = 10, each by
less than 0.01. One window of ten frames is one draw. This script asks two questions of
the detectors ``make reproduce`` trains for the protocol (each room left out,
:data:`~ospace_lib.experiments.beyond.LODO`, seed 0):

1. **Does another rule for the cut do better from the same k frames?** On the same rung of
   the calibration ladder that ``adapt`` picks, each T's cut chosen by: ``adapt``'s rule
   (F1 on the k frames, ties to their label-free cut); the same with ties to the lowest cut;
   F1 smoothed over the neighbouring cuts (two grid steps each side); the detector's trained
   cut, kept after the calibration; the label-free cut re-chosen at every frame from
   every frame seen so far, labelled ones included (``OnlineCalibration``'s rule, on the
   calibrated probabilities); and, not a cut rule but a rung rule, each T on its own rung
   of ``adapt``'s calibration ladder (the rung with the best F1 at that T on the k frames,
   where ``adapt`` takes one rung for both T by their summed F1). Beside them, the best cut in hindsight of the frames scored
   (a bound for any rule that only picks the cut). Each scored on the protocol's frames
   and, to choose by, on frames 10 to 19, which the protocol never scores (k = 5 and 10).
2. **Every window.** For each room, windows of k consecutive labelled frames across the
   whole sequence (every 5th frame a start, at most ``--windows`` of them, evenly spaced),
   ``det.adapt`` and ``GCFF(**FIXED_GCFF).tune`` on each window, both scored on every frame
   outside it. For each (dataset, T): the mean F1 of each, the mean difference and its
   standard error, and in how many windows the adapted detector is at least GCFF; then the
   same for ``adapt`` with its ties going to the lowest cut (section 1's second rule) and
   with each T on its own rung (section 1's rung rule), and the means over the four datasets.

Not a test: about 6 minutes on the 2-core CPU before the rung rule, 11 with it (three
trainings, then the windows; the AMD machine, 5 min 33 s and 11 min 10 s).

    python benchmarks/adapt_windows.py [--k 10] [--windows 24] [--sections 1,2]
                                       [--scene-orientation-noise S] [--json out.json]

``--scene-orientation-noise S`` trains with the synthetic scenes drawn at that orientation
noise (radians) instead of the committed 0.35, as ``scene_variants.py`` does.
"""

import argparse
import json
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from _folds import f1s  # noqa: E402

TS = ("2/3", "1")


# ----------------------------------------------------------------------------- 1. cut rules

def _table(frames, probs, cuts) -> dict:
    """``{cut: {T: F1}}`` of the frames cut from ``probs`` at each of ``cuts``."""
    from ospace_lib.beyond.adapt import sweep_cuts

    return {c: dict(zip(TS, f1s(frames, g))) for c, g in sweep_cuts(frames, probs, cuts).items()}


def _smoothed(table, width=2):
    """Each cut's F1 averaged with its ``width`` neighbours on each side."""
    cuts = sorted(table)
    return {c: {T: float(np.mean([table[x][T] for x in cuts[max(0, a - width): a + width + 1]])) for T in TS}
            for a, c in enumerate(cuts)}


def _online_groups(det, frames, probs, feats, first: int, fallback: dict) -> dict:
    """Each T's groups of ``frames[first:]``, each frame cut at the label-free cut of
    ``frames[:t + 1]`` (every frame seen so far), on the given (calibrated) probabilities."""
    from ospace_lib.beyond.adapt import _agreement, _frame_sums, _pick
    from ospace_lib.groups import labels_to_groups

    n_gcff, cuts = len(det.gcff_grid), list(det.CUTS)
    sums, seen = 0.0, 0
    out = {T: [] for T in TS}
    for t, (f, p, X) in enumerate(zip(frames, probs, feats)):
        labels = None
        if f.n_people >= 2:
            labels, agreement = _frame_sums(f.n_people, p, X, n_gcff, cuts)
            sums, seen = sums + agreement, seen + 1
        if t < first:
            continue
        table = _agreement(sums / seen, cuts) if seen else None
        for T in TS:
            if labels is None:
                out[T].append([(int(i),) for i in f.ids])
                continue
            c = _pick(table, T, fallback[T])
            out[T].append(labels_to_groups(f.ids, labels[cuts.index(c)]))
    return out


def per_t_rungs(det, labelled, test, cache) -> dict:
    """Each T's groups of ``test`` when each T takes its own rung of ``adapt``'s ladder: the
    rung with the best F1 at that T on the ``labelled`` frames (ties to the stronger
    penalty, as ``adapt``'s), where ``adapt`` takes one rung for both by their summed F1.
    Each rung is ``adapt`` held to that one penalty."""
    from ospace_lib.beyond.adapt import ADAPT_RIDGES, adapt

    labelled = [f for f in labelled if f.n_people >= 2]   # the frames adapt fits and scores
    rungs = [adapt(det, labelled, cache=cache, ridges=(r,)) for r in ADAPT_RIDGES]
    out = {}
    for i, T in enumerate(TS):
        best = max(reversed(rungs), key=lambda a: round(f1s(labelled, a.predict_frames(labelled, T=T))[i], 9))
        out[T] = best.predict_frames(test, T=T)
    return out


def rule_rows(data, lodo, cache, out, ks=(5, 10, 20)):
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.beyond.adapt import _pick
    from ospace_lib.experiments.newroom import DATASETS, FIRST
    from ospace_lib.reference import FIXED_GCFF

    rules = ("adapt", "ties to the lowest cut", "F1 smoothed over 5 cuts", "the trained cut",
             "label-free, every frame so far", "each T its own rung", "best cut in hindsight", "GCFF tuned on the k")
    parts = {"protocol (frames 20 on)": FIRST, "frames 10 to 19": 10}
    print("## 1. The cut chosen from the k labelled frames by other rules (F1 T=2/3 / T=1)\n")
    for part, start in parts.items():
        for k in ks:
            if start < k:
                continue
            print(f"### k = {k}, scored on the {part}\n")
            print("| rule | mean | " + " | ".join(DATASETS) + " | cells at least GCFF |")
            print("|---|---|" + "---|" * len(DATASETS) + "---|")
            rows = {r: {} for r in rules}
            for name in DATASETS:
                det, frames = lodo[name], data[name].frames
                stop = len(frames) if start == FIRST else 20
                lab, test = frames[:k], frames[start:stop]
                a = det.adapt(lab, cache=cache)
                cuts = a.thresholds_
                # the stream: every frame up to the last scored one, the labelled ones first
                stream = frames[:stop]
                sp = a.frame_probabilities(stream, cache)
                labelled = [i for i in range(k) if stream[i].n_people >= 2]
                tl = _table([stream[i] for i in labelled], [sp[i] for i in labelled], det.CUTS)
                tt = _table(test, sp[start:], det.CUTS)
                sm = _smoothed(tl)
                chosen = {"adapt": cuts,
                          "ties to the lowest cut": {T: _pick(tl, T, 0.0) for T in TS},
                          "F1 smoothed over 5 cuts": {T: _pick(sm, T, cuts[T]) for T in TS},
                          "the trained cut": det.thresholds_}
                for r, c in chosen.items():
                    rows[r][name] = [tt[c[T]][T] for T in TS]
                g = _online_groups(det, stream, sp, [a._features(f, cache) for f in stream], start, cuts)
                rows["label-free, every frame so far"][name] = [f1s(test, g[T])[i] for i, T in enumerate(TS)]
                g = per_t_rungs(det, lab, test, cache)
                rows["each T its own rung"][name] = [f1s(test, g[T])[i] for i, T in enumerate(TS)]
                rows["best cut in hindsight"][name] = [max(v[T] for v in tt.values()) for T in TS]
                fixed = GCFF(**FIXED_GCFF)
                rows["GCFF tuned on the k"][name] = [f1s(test, fixed.tune(lab, T=T).predict_frames(test))[i]
                                                     for i, T in enumerate(TS)]
            gc = rows["GCFF tuned on the k"]
            for r in rules:
                m = np.mean(list(rows[r].values()), axis=0)
                wins = sum(rows[r][n][i] >= gc[n][i] - 1e-9 for n in DATASETS for i in range(2))
                print(f"| {r} | {m[0]:.3f} / {m[1]:.3f} | "
                      + " | ".join(f"{rows[r][n][0]:.3f} / {rows[r][n][1]:.3f}" for n in DATASETS)
                      + f" | {'' if r.startswith('GCFF') else f'{wins} of 8'} |")
            print()
            out["rules"][f"k={k} {part}"] = rows


# ----------------------------------------------------------------------------- 2. every window

def window_starts(n: int, k: int, most: int, step: int = 5) -> list:
    """Starts of windows of ``k`` frames in ``n``: every ``step``-th frame, thinned evenly
    to at most ``most``."""
    starts = list(range(0, n - k + 1, step))
    if len(starts) > most:
        starts = [starts[int(round(i))] for i in np.linspace(0, len(starts) - 1, most)]
    return starts


def window_rows(data, lodo, cache, out, k: int, most: int):
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.beyond.adapt import _pick
    from ospace_lib.experiments.newroom import DATASETS
    from ospace_lib.reference import FIXED_GCFF

    rules = ("adapt", "adapt, ties to the lowest cut", "adapt, each T its own rung")
    print(f"## 2. Every window of {k} labelled frames, scored on every frame outside it (F1)\n")
    print("| dataset | T | rule | windows | the rule | GCFF tuned on the window | rule - GCFF (s.e.) "
          "| windows rule >= GCFF |")
    print("|---|---|---|---|---|---|---|---|")
    fixed = GCFF(**FIXED_GCFF)
    memo = {}

    def gcff_groups(name, g):
        """GCFF's groups of every frame of ``name`` at ``g``'s setting (computed once a setting)."""
        key = (name, g.stride, g.mdl)
        if key not in memo:
            memo[key] = g.predict_frames(data[name].frames)
        return memo[key]

    means = {r: [] for r in rules + ("GCFF",)}
    for name in DATASETS:
        det, frames = lodo[name], data[name].frames
        starts = window_starts(len(frames), k, most)
        f1 = {r: [] for r in rules + ("GCFF",)}          # one [T=2/3, T=1] a window
        for s in starts:
            window = frames[s:s + k]
            rest = [i for i in range(len(frames)) if not s <= i < s + k]
            test = [frames[i] for i in rest]
            a = det.adapt(window, cache=cache)
            labelled = [f for f in window if f.n_people >= 2]
            tl = _table(labelled, a.frame_probabilities(labelled, cache), det.CUTS)
            low = {T: _pick(tl, T, 0.0) for T in TS}
            tt = _table(test, a.frame_probabilities(test, cache), sorted({*a.thresholds_.values(), *low.values()}))
            f1["adapt"].append([tt[a.thresholds_[T]][T] for T in TS])
            f1["adapt, ties to the lowest cut"].append([tt[low[T]][T] for T in TS])
            g = per_t_rungs(det, window, test, cache)
            f1["adapt, each T its own rung"].append([f1s(test, g[T])[i] for i, T in enumerate(TS)])
            tuned = {T: gcff_groups(name, fixed.tune(window, T=T)) for T in TS}
            f1["GCFF"].append([f1s(test, [tuned[T][j] for j in rest])[i] for i, T in enumerate(TS)])
        f1 = {r: np.array(v) for r, v in f1.items()}
        out["windows"][name] = {"starts": starts, **{r: v.tolist() for r, v in f1.items()}}
        for r in means:
            means[r].append(f1[r].mean(axis=0))
        for i, T in enumerate(TS):
            for r in rules:
                d = f1[r][:, i] - f1["GCFF"][:, i]
                se = d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("nan")
                print(f"| {name} | {T} | {r} | {len(d)} | {f1[r][:, i].mean():.3f} | {f1['GCFF'][:, i].mean():.3f} | "
                      f"{d.mean():+.3f} ({se:.3f}) | {int(np.sum(d >= -1e-9))} of {len(d)} |")
    print("\nMeans over the four datasets (F1 T=2/3 / T=1):", "; ".join(
        f"{r} {np.mean(v, axis=0)[0]:.3f} / {np.mean(v, axis=0)[1]:.3f}" for r, v in means.items()))
    print()


def main():
    from _folds import lodo_detectors
    from ospace_lib import load_dataset
    from ospace_lib.beyond.affinity import FeatureCache
    from ospace_lib.experiments.beyond import ALL_DATASETS

    ap = argparse.ArgumentParser()
    ap.add_argument("--sections", default="1,2")
    ap.add_argument("--k", type=int, default=10, help="labelled frames a window (section 2)")
    ap.add_argument("--windows", type=int, default=24, help="at most this many windows a room (section 2)")
    ap.add_argument("--scene-orientation-noise", type=float, default=None,
                    help="train with synthetic scenes of this orientation noise (rad) instead of the committed ones")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    sections = {int(x) for x in args.sections.split(",")}
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    cache = FeatureCache()
    lodo = lodo_detectors(data, cache, args.scene_orientation_noise)
    out = {"rules": {}, "windows": {}}
    if 1 in sections:
        rule_rows(data, lodo, cache, out)
    if 2 in sections:
        window_rows(data, lodo, cache, out, args.k, args.windows)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
