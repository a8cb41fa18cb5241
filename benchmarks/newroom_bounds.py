"""Why the new-room targets resist: bounds on the cut, and the adaptations tried.

Two targets of the new-room protocol are not met: adapted on 10 frames, at least GCFF
tuned on the same 10 frames on every dataset at both T; and at 0.2 m / 30 degrees of
tracker noise, at most 0.05 of F1 lost. This script asks how far the pair model's own
probabilities could go, with the detectors ``make reproduce`` trains (each room left out:
:data:`~ospace_lib.experiments.beyond.LODO`):

1. **The cut in hindsight.** On each room's scored frames (after the first 20), the
   zero-shot and the 10-frame adapted detector at their own cuts, and at the single cut
   that scores best on those frames themselves (no rule that only re-cuts the same
   probabilities can beat it), beside GCFF tuned on the same 10 frames.
2. **Other adaptations** on the first k = 5, 10, 20 frames, scored on the same frames:
   ``det.adapt`` as it is; the same candidates chosen by leave-one-frame-out F1 instead
   of F1 on the frames they were fitted on, with "leave the detector as it is" among them;
   boosting 20 more trees (depth 2, shrinkage 0.1) on the room's labelled pairs, on top of
   the frozen model, the cut chosen on out-of-fold probabilities; and the co-membership of
   GCFF tuned on the same frames (one column a T) added to the calibration's GCFF columns;
   for each T, GCFF tuned on the frames instead of the detector wherever it has the
   higher leave-one-frame-out F1 on them; the last two together (the tuned column in
   the calibration, then the same choice against GCFF); and the same choice against GCFF
   tuned only over the six settings the pair features hold (a grid ten frames can choose
   from with less luck than ``GCFF.tune``'s 72). With ``--validation``, the last two
   choices and ``adapt`` are also scored on frames the protocol never scores: adapted on
   the first k = 5 or 10 frames, scored on frames 10 to 19.
3. **Noise.** The put-forward detector on Cocktail Party's test frames perturbed by 0.2 m
   and 30 degrees (the report's five draws): as it is, with the label-free cut chosen
   from the validation frames perturbed the same way (unlabelled, not the scored frames),
   with the cuts tuned on those perturbed validation frames and their labels (three noisy
   copies), with the label-free cut of each draw's own perturbed frames (what
   ``calibrate_on`` would do on the robot's unlabelled frames), and with the best cuts in
   hindsight: one for all five draws (what the best rule that sets a cut for this noise
   could reach) and one for each draw; how much the five-draw mean moves (five other
   draws, and twenty draws that hold the report's five). Then a test-time smoothing for a
   known noise: each noisy frame's probabilities averaged over 16 copies of it perturbed
   again by half that noise, at the detector's own cuts; on the test draws and, to judge
   it, on five draws of the validation frames perturbed the same way.
4. **A cut for rooms no training set shows, chosen by leaving rooms out.** The committed
   cut is tuned on the training datasets' own validation parts, where the detector knows
   the room. Could a cut chosen for unseen rooms do better there? For each room, the
   cut that scores best on the *other* rooms, each scored zero-shot by the detector that
   left it out (all frames; Coffee Break's two sequences are one room), beside the
   detector's own cut and each room's best cut in hindsight.
5. **The label-free cut online.** ``calibrate`` reads every frame of a room at once
   (what ``pretrained(calibrate_on=frames)`` does). A detector that must decide frame by
   frame, as ``pretrained()`` with no frames given, could only choose its cut from the
   frames seen so far. Zero-shot, all frames, each frame cut where the label-free rule
   picks on: that frame alone; the last 5 or 20 frames; every frame so far (a robot that
   keeps what it has seen); beside the detector's own cut and ``calibrate`` on the
   whole sequence (which reads frames not yet seen); and the library's
   :class:`~ospace_lib.beyond.adapt.OnlineCalibration` (what ``GroupTracker(calibrate=True)``
   runs), which should give the "every frame so far" row.

Not a test: on the 2-core CPU, sections 1 and 2 with ``--validation`` take about half an hour
(three trainings, then the adaptations' leave-one-frame-out loops; 24 min on the AMD machine);
the others a few minutes each.

    python benchmarks/newroom_bounds.py [--sections 1,2,3,4,5] [--validation] [--scene-orientation-noise S] [--json out.json]

``--scene-orientation-noise S`` trains every detector with the synthetic scenes drawn with
that orientation noise (radians) instead of the committed 0.35 (``scene_variants.py``).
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
CUTS = tuple(np.round(np.arange(0.05, 0.951, 0.025), 3))   # finer than the detector's grid


def scored(det, frames, cache, probs=None):
    probs = det.frame_probabilities(frames, cache) if probs is None else probs
    return [f1s(frames, det.predict_frames(frames, T=T, probabilities=probs))[k] for k, T in enumerate(TS)]


def hindsight(frames, probs):
    """The best single cut of :data:`CUTS` on these frames, each T."""
    from ospace_lib.beyond.adapt import sweep_cuts

    table = [f1s(frames, g) for g in sweep_cuts(frames, probs, CUTS).values()]
    return np.max(table, axis=0).tolist()


# --------------------------------------------------------------------------- adaptations tried

def _fit(det, frames, feats, raw, ridge, n_gcff):
    """(calibration, cuts) of ``det.adapt``'s rung ``ridge`` (None: leave the detector as it is)."""
    from ospace_lib.beyond.adapt import fit_rung

    if ridge is None:
        return None, dict(det.thresholds_)
    cal, _, cuts, _ = fit_rung(frames, feats, raw, [X[:, -n_gcff:] for X in feats], ridge, n_gcff, det.CUTS)
    return cal, cuts


def _groups(frames, probs, cuts):
    """Each T's groups of the frames, average linkage cut at ``cuts[T]``."""
    from ospace_lib.beyond.affinity import _cut

    return {T: _cut(frames, probs, cuts[T]) for T in TS}


def cross_validated(det, frames, test, cache):
    """``adapt``'s rungs and "as it is", chosen by leave-one-frame-out F1 (both T summed)."""
    from ospace_lib.beyond.adapt import ADAPT_RIDGES, apply_calibration

    n_gcff = len(det.gcff_grid)
    frames = [f for f in frames if f.n_people >= 2]
    feats = [det._features(f, cache) for f in frames]
    raw = det.frame_probabilities(frames, cache)
    rungs = (None,) + tuple(reversed(ADAPT_RIDGES))          # simplest first: ties go to it
    score = []
    for ridge in rungs:
        pred = {T: [None] * len(frames) for T in TS}
        for h in range(len(frames)):
            keep = [i for i in range(len(frames)) if i != h]
            cal, cuts = _fit(det, [frames[i] for i in keep], [feats[i] for i in keep], [raw[i] for i in keep],
                             ridge, n_gcff)
            p = raw[h] if cal is None else apply_calibration(cal, raw[h], feats[h][:, -n_gcff:])
            for T, g in _groups([frames[h]], [p], cuts).items():
                pred[T][h] = g[0]
        score.append(sum(f1s(frames, pred[T])[k] for k, T in enumerate(TS)))
    ridge = rungs[int(np.argmax(np.round(score, 9)))]
    cal, cuts = _fit(det, frames, feats, raw, ridge, n_gcff)
    tf = [det._features(f, cache) for f in test]
    tp = det.frame_probabilities(test, cache)
    tp = tp if cal is None else [apply_calibration(cal, p, X[:, -n_gcff:]) for p, X in zip(tp, tf)]
    g = _groups(test, tp, cuts)
    return [f1s(test, g[T])[k] for k, T in enumerate(TS)]


def _boost(X, s0, y, trees=20, rate=0.1, depth=2, leaf=20):
    from sklearn.tree import DecisionTreeRegressor

    out, s = [], s0.copy()
    for _ in range(trees):
        p = 1.0 / (1.0 + np.exp(-np.clip(s, -35, 35)))
        w = np.maximum(p * (1 - p), 1e-6)
        t = DecisionTreeRegressor(max_depth=depth, min_samples_leaf=leaf, random_state=0).fit(X, (y - p) / w,
                                                                                            sample_weight=w)
        s = s + rate * t.predict(X)
        out.append(t)
    return out


def _boosted(trees, X, s0, rate=0.1):
    s = s0 + rate * sum(t.predict(X) for t in trees) if trees else s0
    return 1.0 / (1.0 + np.exp(-np.clip(s, -35, 35)))


def refit_trees(det, frames, test, cache, folds=5):
    """20 more trees on the room's labelled pairs; the cut chosen on out-of-fold probabilities."""
    from ospace_lib.beyond.adapt import _logit, _pair_targets, fit_rung

    frames = [f for f in frames if f.n_people >= 2]
    feats = [det._features(f, cache) for f in frames]
    raw = [_logit(p) for p in det.frame_probabilities(frames, cache)]
    ys = [_pair_targets(f) for f in frames]
    fold = np.arange(len(frames)) % min(folds, len(frames))
    oof = [None] * len(frames)
    for h in np.unique(fold):
        tr = np.flatnonzero(fold != h)
        trees = _boost(np.vstack([feats[i] for i in tr]), np.concatenate([raw[i] for i in tr]),
                       np.concatenate([ys[i] for i in tr]))
        for i in np.flatnonzero(fold == h):
            oof[i] = _boosted(trees, feats[i], raw[i])
    _, _, cuts, _ = fit_rung(frames, feats, oof, None, float("inf"), len(det.gcff_grid), det.CUTS)  # cut only
    trees = _boost(np.vstack(feats), np.concatenate(raw), np.concatenate(ys))
    tp = [_boosted(trees, det._features(f, cache), _logit(p))
          for f, p in zip(test, det.frame_probabilities(test, cache))]
    g = _groups(test, tp, cuts)
    return [f1s(test, g[T])[k] for k, T in enumerate(TS)]


def column_adapter(det, frames, cache):
    """``adapt`` with the co-membership of GCFF tuned on the frames (one column a T) among
    the calibration's GCFF columns; returns ``predict(test) -> {T: groups}``."""
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.beyond.adapt import ADAPT_RIDGES, apply_calibration, fit_rung
    from ospace_lib.reference import FIXED_GCFF

    n_gcff = len(det.gcff_grid)
    frames = [f for f in frames if f.n_people >= 2]
    tuned = [GCFF(**FIXED_GCFF).tune(frames, T=T) for T in TS]

    def columns(fs):
        """Each frame's GCFF columns: the detector's grid, then the tuned GCFF of each T."""
        out = []
        for f in fs:
            X = det._features(f, cache)
            i, j = np.triu_indices(f.n_people, 1)
            labs = [g.partition(f.xy, f.yaw) for g in tuned]
            out.append(np.hstack([X[:, X.shape[1] - n_gcff:],
                                  np.column_stack([(lab[i] == lab[j]).astype(float) for lab in labs])]))
        return out

    feats = [det._features(f, cache) for f in frames]
    raw = det.frame_probabilities(frames, cache)
    G = columns(frames)
    best = None
    for ridge in reversed(ADAPT_RIDGES):                     # ties to the stronger penalty, as adapt
        cal, _, cuts, table = fit_rung(frames, feats, raw, G, ridge, n_gcff, det.CUTS)
        s = round(sum(table[cuts[T]][T] for T in TS), 9)
        if best is None or s > best[0]:
            best = (s, cal, cuts)
    _, cal, cuts = best

    def predict(test):
        tp = det.frame_probabilities(test, cache)
        if cal is not None:
            tp = [apply_calibration(cal, p, g) if len(p) else p for p, g in zip(tp, columns(test))]
        return _groups(test, tp, cuts)

    return predict


def plain_adapter(det, frames, cache):
    """``det.adapt`` as committed; returns ``predict(test) -> {T: groups}``."""
    a = det.adapt(frames, cache=cache)
    return lambda test: {T: a.predict_frames(test, T=T) for T in TS}


def tuned_gcff_column(det, frames, test, cache):
    """F1 on ``test`` of :func:`column_adapter` fitted on ``frames``."""
    g = column_adapter(det, frames, cache)(test)
    return [f1s(test, g[T])[k] for k, T in enumerate(TS)]


def gcff_fallback(det, frames, test, cache, adapter=plain_adapter, feature_grid=False):
    """For each T, the ``adapter``'s detection or GCFF tuned on the frames, whichever has the
    higher leave-one-frame-out F1 on the frames (ties to the adapter). ``feature_grid``:
    GCFF tuned over the six settings the pair features hold (``GCFF_GRID``) instead of
    ``GCFF.tune``'s whole grid."""
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.beyond.affinity import GCFF_GRID
    from ospace_lib.reference import FIXED_GCFF

    grid = {}
    if feature_grid:
        grid = {"strides": sorted({s for s, _ in GCFF_GRID}), "mdls": sorted({m for _, m in GCFF_GRID})}
    fixed = GCFF(**FIXED_GCFF)
    n = len(frames)
    pa = {T: [None] * n for T in TS}
    pg = {T: [None] * n for T in TS}
    for h in range(n):
        keep = [f for i, f in enumerate(frames) if i != h]
        held = adapter(det, keep, cache)([frames[h]])
        for T in TS:
            pa[T][h] = held[T][0]
            pg[T][h] = fixed.tune(keep, T=T, **grid).predict_frames([frames[h]])[0]
    a = adapter(det, frames, cache)(test)
    out = []
    for k, T in enumerate(TS):
        use_gcff = f1s(frames, pg[T])[k] > f1s(frames, pa[T])[k]
        g = fixed.tune(frames, T=T, **grid).predict_frames(test) if use_gcff else a[T]
        out.append(f1s(test, g)[k])
    return out


def main():
    from _folds import lodo_detectors
    from ospace_lib import load_dataset
    from ospace_lib.beyond.affinity import FeatureCache
    from ospace_lib.experiments.beyond import ALL_DATASETS

    ap = argparse.ArgumentParser()
    ap.add_argument("--sections", default="1,2,3,4,5")
    ap.add_argument("--json", default=None)
    ap.add_argument("--validation", action="store_true")
    ap.add_argument("--scene-orientation-noise", type=float, default=None,
                    help="train with synthetic scenes of this orientation noise (rad) instead of the committed ones")
    args = ap.parse_args()
    sections = {int(x) for x in args.sections.split(",")}
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    cache = FeatureCache()
    lodo = lodo_detectors(data, cache, args.scene_orientation_noise) if sections & {1, 2, 4, 5} else {}
    out = {"hindsight": {}, "variants": {}, "noise": {}, "room_cut": {}, "online_cut": {}}

    fmt = lambda v: f"{v[0]:.3f} / {v[1]:.3f}"  # noqa: E731
    if sections & {1, 2}:
        hindsight_rows(data, lodo, cache, out, fmt)
    if 2 in sections:
        variant_rows(data, lodo, cache, out, fmt, validation=args.validation)
    if 3 in sections:
        noise_rows(data, out, fmt)
    if 4 in sections:
        room_cut_rows(data, lodo, cache, out, fmt)
    if 5 in sections:
        online_cut_rows(data, lodo, cache, out, fmt)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


def hindsight_rows(data, lodo, cache, out, fmt):
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.experiments.newroom import DATASETS, FIRST
    from ospace_lib.reference import FIXED_GCFF

    print("## 1. The cut in hindsight, on the frames after the first 20 (F1 T=2/3 / T=1)\n")
    print("| dataset | zero-shot | its best cut | k=10 | its best cut | GCFF tuned on the 10 |")
    print("|---|---|---|---|---|---|")
    for name in DATASETS:
        frames = data[name].frames
        test, det = frames[FIRST:], lodo[name]
        a10 = det.adapt(frames[:10], cache=cache)
        row = {}
        for key, d in (("zero-shot", det), ("k=10", a10)):
            probs = d.frame_probabilities(test, cache)
            row[key], row[key + " best cut"] = scored(d, test, cache, probs), hindsight(test, probs)
        fixed = GCFF(**FIXED_GCFF)
        row["GCFF k=10"] = [f1s(test, fixed.tune(frames[:10], T=T).predict_frames(test))[k] for k, T in enumerate(TS)]
        out["hindsight"][name] = row
        print(f"| {name} | {fmt(row['zero-shot'])} | {fmt(row['zero-shot best cut'])} | {fmt(row['k=10'])} | "
              f"{fmt(row['k=10 best cut'])} | {fmt(row['GCFF k=10'])} |", flush=True)


def variant_rows(data, lodo, cache, out, fmt, validation=False):
    from ospace_lib.experiments.newroom import DATASETS, FIRST, KS

    print("\n## 2. Adaptations tried, mean over the four datasets (and the k=10 cells below GCFF k=10)\n")
    methods = {"adapt (as committed)": lambda d, fr, te: scored(d.adapt(fr, cache=cache), te, cache),
               "leave-one-frame-out choice": lambda d, fr, te: cross_validated(d, fr, te, cache),
               "20 more trees": lambda d, fr, te: refit_trees(d, fr, te, cache),
               "tuned GCFF column": lambda d, fr, te: tuned_gcff_column(d, fr, te, cache),
               "GCFF tuned on the frames where it wins leave-one-frame-out": lambda d, fr, te: gcff_fallback(
                   d, fr, te, cache),
               "tuned GCFF column, and GCFF where it wins leave-one-frame-out": lambda d, fr, te: gcff_fallback(
                   d, fr, te, cache, adapter=column_adapter),
               "GCFF at the features' six settings where it wins leave-one-frame-out": lambda d, fr, te: gcff_fallback(
                   d, fr, te, cache, feature_grid=True)}
    print("| adaptation | " + " | ".join(f"k={k}" for k in KS) + " | k=10 cells below GCFF k=10 |")
    print("|---|" + "---|" * len(KS) + "---|")
    for label, fn in methods.items():
        cells = {name: {k: fn(lodo[name], data[name].frames[:k], data[name].frames[FIRST:]) for k in KS}
                 for name in DATASETS}
        out["variants"][label] = variant_row(label, cells, KS, {n: out["hindsight"][n]["GCFF k=10"] for n in DATASETS},
                                             fmt)
    if validation:
        validation_rows(data, lodo, cache, out, fmt, {k: methods[k] for k in VALIDATED})


#: The adaptations :func:`validation_rows` scores on frames the protocol never scores.
VALIDATED = ("adapt (as committed)", "tuned GCFF column, and GCFF where it wins leave-one-frame-out",
             "GCFF at the features' six settings where it wins leave-one-frame-out")
#: Those frames: after the first 10 (the most any k here reads), before the protocol's first scored one.
VALIDATION = slice(10, 20)


def validation_rows(data, lodo, cache, out, fmt, methods):
    """Adaptations on the first k = 5, 10 frames scored on :data:`VALIDATION` (frames the
    new-room protocol never scores), beside GCFF tuned on the same k frames."""
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.experiments.newroom import DATASETS
    from ospace_lib.reference import FIXED_GCFF

    ks = (5, 10)
    print(f"\nThe same adaptations on frames {VALIDATION.start} to {VALIDATION.stop - 1} (never scored by the "
          "protocol), mean over the four datasets:\n")
    print("| adaptation | " + " | ".join(f"k={k}" for k in ks) + " | k=10 cells below GCFF k=10 |")
    print("|---|" + "---|" * len(ks) + "---|")
    gcff = {n: {k: [f1s(data[n].frames[VALIDATION], GCFF(**FIXED_GCFF).tune(data[n].frames[:k], T=T)
                        .predict_frames(data[n].frames[VALIDATION]))[i] for i, T in enumerate(TS)] for k in ks}
            for n in DATASETS}
    rows = {label: {n: {k: fn(lodo[n], data[n].frames[:k], data[n].frames[VALIDATION]) for k in ks} for n in DATASETS}
            for label, fn in methods.items()}
    rows["GCFF tuned on the k frames"] = gcff
    out["variants_validation"] = {}
    for label, cells in rows.items():
        out["variants_validation"][label] = variant_row(label, cells, ks, {n: gcff[n][10] for n in gcff}, fmt)


def variant_row(label, cells, ks, gcff_k10, fmt) -> dict:
    """Print one adaptation's table row (its mean over the datasets at each k, and the
    k=10 cells below ``gcff_k10``, GCFF tuned on 10 frames, ``{dataset: [F1 each T]}``)
    and return it for ``--json``; ``cells``: ``{dataset: {k: [F1 each T]}}``."""
    means = [np.mean([c[k] for c in cells.values()], axis=0).tolist() for k in ks]
    below = [f"{n} T={T}" for n, c in cells.items() for i, T in enumerate(TS) if c[10][i] < gcff_k10[n][i]]
    print(f"| {label} | " + " | ".join(fmt(m) for m in means) + f" | {', '.join(below) or 'none'} |", flush=True)
    return {"cells": {n: {str(k): v for k, v in c.items()} for n, c in cells.items()},
            "means": dict(zip(map(str, ks), means)), "below_gcff_k10": below}


def noise_rows(data, out, fmt):
    import copy

    import ospace_lib
    from ospace_lib.beyond.scenes import perturb_frame
    from ospace_lib.experiments.robustness import HEADLINE, perturbed_sets
    from ospace_lib.experiments.splits import split_parts

    print("\n## 3. Noise: Cocktail Party's test frames at 0.2 m / 30 degrees (five draws)\n")
    det = ospace_lib.pretrained("affinity")
    cp = data["CocktailParty"]
    parts = split_parts(len(cp), "seq80")
    test = list(cp.frames[parts["test"]])
    draws = perturbed_sets(test, draws=5, seed=0)[HEADLINE]
    rng = np.random.default_rng(7)
    val = [perturb_frame(f, rng, HEADLINE[0], np.radians(HEADLINE[1])) for f in cp.frames[parts["val"]]]
    tuned = copy.copy(det)
    tuned.thresholds_ = dict(det.thresholds_)
    tuned.history = {}
    tuned.tune(val + [perturb_frame(f, rng, HEADLINE[0], np.radians(HEADLINE[1]))
                      for _ in range(2) for f in cp.frames[parts["val"]]])
    clean = scored(det, test, None)
    draw_probs = [det.frame_probabilities(fr) for fr in draws]
    rows = {"clean": clean,
            "as it is": np.mean([scored(det, fr, None, ps) for fr, ps in zip(draws, draw_probs)], axis=0).tolist(),
            "label-free cut from noisy validation frames": np.mean([scored(det.calibrate(val), fr, None)
                                                                    for fr in draws], axis=0).tolist(),
            "cuts tuned on noisy labelled validation frames": np.mean([scored(tuned, fr, None) for fr in draws],
                                                                      axis=0).tolist(),
            "label-free cut from the scored noisy frames themselves": np.mean(
                [scored(det.calibrate(fr), fr, None) for fr in draws], axis=0).tolist(),
            "one cut for every draw, in hindsight (the five draws pooled)": hindsight(
                [f for fr in draws for f in fr], [p for ps in draw_probs for p in ps]),
            "best cut of each draw, in hindsight": np.mean([hindsight(fr, ps) for fr, ps in zip(draws, draw_probs)],
                                                           axis=0).tolist()}
    # how much the five-draw mean itself moves: five other draws, and twenty (the report's
    # five among them)
    rows["as it is, five other draws"] = np.mean(
        [scored(det, fr, None) for fr in perturbed_sets(test, draws=5, seed=1)[HEADLINE]], axis=0).tolist()
    rows["as it is, twenty draws"] = np.mean(
        [scored(det, fr, None) for fr in perturbed_sets(test, draws=20, seed=0)[HEADLINE]], axis=0).tolist()
    # test-time smoothing: each noisy frame's probabilities averaged over copies of it
    # perturbed again by half the noise, the detector's own cuts (judged first on the
    # validation frames, five draws of their own)
    label = "averaged over 16 copies re-perturbed by half the noise"
    rows[label] = np.mean([scored(det, fr, None, smoothed_probabilities(det, fr, d))
                           for d, fr in enumerate(draws)], axis=0).tolist()
    vdraws = perturbed_sets(list(cp.frames[parts["val"]]), draws=5, seed=1)[HEADLINE]
    out["noise_validation"] = {
        "as it is": np.mean([scored(det, fr, None) for fr in vdraws], axis=0).tolist(),
        label: np.mean([scored(det, fr, None, smoothed_probabilities(det, fr, d))
                        for d, fr in enumerate(vdraws)], axis=0).tolist()}
    out["noise"] = rows
    print("| detector | F1 | lost at T=2/3 |")
    print("|---|---|---|")
    for k, v in rows.items():
        print(f"| {k} | {fmt(v)} | {clean[0] - v[0]:.3f} |")
    print("\nThe same perturbation of Cocktail Party's validation frames (five draws of their own):\n")
    print("| detector | F1 |")
    print("|---|---|")
    for k, v in out["noise_validation"].items():
        print(f"| {k} | {fmt(v)} |")


def smoothed_probabilities(det, frames, draw: int, copies: int = 16, share: float = 0.5):
    """Each frame's pair probabilities averaged over ``copies`` copies of it perturbed again
    by ``share`` of the headline noise (seeded by ``draw``): a smoothing of the detector
    over the noise it is known to see."""
    from ospace_lib.beyond.scenes import perturb_frame
    from ospace_lib.experiments.robustness import HEADLINE

    rng = np.random.default_rng([99, draw])
    out = []
    for f in frames:
        again = [perturb_frame(f, rng, HEADLINE[0] * share, np.radians(HEADLINE[1]) * share) for _ in range(copies)]
        out.append(np.mean(det.frame_probabilities(again), axis=0))
    return out


def room_cut_rows(data, lodo, cache, out, fmt):
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.experiments.beyond import LODO

    room = {n: left for left, names in LODO.items() for n in names}
    cuts = lodo[next(iter(lodo))].CUTS
    table = {}
    for name, det in lodo.items():
        frames = list(data[name].frames)
        got = sweep_cuts(frames, det.frame_probabilities(frames, cache), cuts)
        table[name] = {float(c): f1s(frames, g) for c, g in got.items()}
    rows = {"its own cut (zero-shot)": [], "the cut best on the other rooms": [], "its best cut in hindsight": []}
    chosen = {}
    for name, det in lodo.items():
        others = [m for m in lodo if room[m] != room[name]]
        mean = {c: np.mean([table[m][c] for m in others], axis=0) for c in table[name]}
        pick = [max(mean, key=lambda c: (round(mean[c][i], 9), -abs(c - 0.5))) for i in (0, 1)]
        chosen[name] = pick
        rows["its own cut (zero-shot)"].append([table[name][det.thresholds_[T]][i] for i, T in enumerate(TS)])
        rows["the cut best on the other rooms"].append([table[name][pick[i]][i] for i in (0, 1)])
        rows["its best cut in hindsight"].append(np.max(list(table[name].values()), axis=0).tolist())
    print("\n## 4. A cut for unseen rooms, chosen by leaving rooms out (all frames, F1 T=2/3 / T=1)\n")
    print("| cut | " + " | ".join(lodo) + " | mean |")
    print("|---|" + "---|" * (len(lodo) + 1))
    for label, v in rows.items():
        print(f"| {label} | " + " | ".join(fmt(x) for x in v) + f" | {fmt(np.mean(v, axis=0))} |")
    print("\ncuts chosen on the other rooms: " + ", ".join(f"{n} {c[0]:g} / {c[1]:g}" for n, c in chosen.items()))
    out["room_cut"] = {"rows": {k: np.asarray(v).tolist() for k, v in rows.items()}, "chosen": chosen,
                       "tables": {n: {str(c): v for c, v in t.items()} for n, t in table.items()}}


def online_cut_rows(data, lodo, cache, out, fmt):
    """Section 5: the label-free cut chosen from the frames seen so far."""
    from ospace_lib.beyond.adapt import OnlineCalibration, _agreement, _frame_sums, _pick, label_free_thresholds, sweep_cuts

    windows = {"that frame alone": 1, "the last 5 frames": 5, "the last 20 frames": 20, "every frame so far": None}
    library = "OnlineCalibration (GroupTracker(calibrate=True)): every frame so far"
    rows = {"its own cut (zero-shot)": [], **{f"label-free, {w}": [] for w in windows}, library: [],
            "calibrate on the whole sequence (reads frames not yet seen)": []}
    for name, det in lodo.items():
        frames = list(data[name].frames)
        n_gcff = len(det.gcff_grid)
        feats = [det._features(f, cache) for f in frames]
        probs = [det._probabilities(X) for X in feats]
        got = sweep_cuts(frames, probs, det.CUTS)
        cuts = list(got)
        # agreement of every cut with every GCFF setting, per frame: precision and recall
        # (the label-free rule's score is the F1 of their means over the frames it reads,
        # best over the settings, as ``calibrate`` scores its frames)
        ok = np.array([f.n_people >= 2 for f in frames])
        pr = np.zeros((len(frames), len(cuts), n_gcff, len(TS), 2))
        for k, f in enumerate(frames):
            if ok[k]:
                pr[k] = _frame_sums(f.n_people, probs[k], feats[k], n_gcff, cuts)[1]
        csum = np.cumsum(pr, axis=0)      # frames of fewer than two people add nothing
        cnt = np.cumsum(ok)

        def pick(k, w, T):
            lo = 0 if w is None else max(0, k - w + 1)
            n = cnt[k] - (cnt[lo - 1] if lo else 0)
            if n == 0:
                return det.thresholds_[T]
            table = _agreement((csum[k] - (csum[lo - 1] if lo else 0)) / n, cuts)
            return _pick(table, T, det.thresholds_[T])   # calibrate's ties

        lf, _ = label_free_thresholds(frames, probs, feats, n_gcff, det.CUTS, prefer=det.thresholds_)
        rows["its own cut (zero-shot)"].append([f1s(frames, got[det.thresholds_[T]])[t] for t, T in enumerate(TS)])
        rows["calibrate on the whole sequence (reads frames not yet seen)"].append(
            [f1s(frames, got[lf[T]])[t] for t, T in enumerate(TS)])
        for label, w in windows.items():
            rows[f"label-free, {label}"].append([f1s(frames, [got[pick(k, w, T)][k] for k in range(len(frames))])[t]
                                                 for t, T in enumerate(TS)])
        # the library's online rule, frame by frame: it should give the row above
        online = {T: OnlineCalibration(det, T=T) for T in TS}
        rows[library].append([f1s(frames, [online[T].update(f, cache) for f in frames])[t] for t, T in enumerate(TS)])
    print("\n## 5. The label-free cut online: chosen from the frames seen so far (zero-shot, all frames, "
          "F1 T=2/3 / T=1)\n")
    print("| cut | " + " | ".join(lodo) + " | mean |")
    print("|---|" + "---|" * (len(lodo) + 1))
    for label, v in rows.items():
        print(f"| {label} | " + " | ".join(fmt(x) for x in v) + f" | {fmt(np.mean(v, axis=0))} |")
    out["online_cut"] = {"rows": {k: np.asarray(v).tolist() for k, v in rows.items()}}


if __name__ == "__main__":
    sys.exit(main())
