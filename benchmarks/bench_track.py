"""The group tracker on Cocktail Party's dense tracks: id switches and F1 on annotated frames.

Cocktail Party's ``.mat`` holds 25,052 tracked frames at 15 Hz, every 75th annotated.
Each detector runs once on every frame; its detections are then replayed through
:class:`ospace_lib.tracking.GroupTracker` with each setting of its causal options:

* ``smooth`` (membership votes over the last n frames: changes who is in which group);
* ``margin`` (hysteresis on the pair detector's probabilities: changes who is in which
  group, and only where the detector is unsure; detectors with pair probabilities);
* ``memory`` (a missing group keeps its id m frames: changes ids and events only).

For each: id switches per minute of tracks (a group's id changing while its members do
not, :func:`~ospace_lib.tracking.id_switches`), groups formed per minute, and F1 at
T=2/3 and T=1 on the annotated frames (the mean over the five sequential blocks of 64,
as the folds report it). The issue's target: with smoothing, F1 not below the per-frame
detector's.

**Cross-fitting** (the pair detector, default): the committed detector was trained on
most of these annotated frames, so its F1 there is in-sample, and anything that changes
its answers can only look worse. Instead five detectors are trained as the put-forward
one is (``cv5-fold1`` .. ``cv5-fold5``: every dataset, the synthetic scenes, Cocktail
Party without the fold's test and validation blocks), and each runs on the stretch of
tracks that leads up to its own test block's annotated frames (a tracked frame belongs
to the block of the next annotated frame). Every frame is then seen by a detector that
never trained on it, and the per-frame F1 is the five folds' (0.855 / 0.595 on the machine that
wrote the report, 0.830 / 0.610 on the AMD machine).
``--part val`` runs each fold's detector on its validation block instead, for choosing
the margin without the test blocks (no id switches then: the stretches overlap).
``--committed`` uses the committed detector everywhere (in-sample, as before).

Also printed, as a bound: of the annotated frames where the per-frame detector is wrong
(T=2/3), how many are one-frame flickers (the frames just before and after agree with
each other and not with it) and how many repeat the same wrong answer over the whole
second before (which no causal filter can fix).

    python benchmarks/bench_track.py [--methods gcff,affinity] [--smooth 0,3,5,9] [--memory 0,15,45]
                                     [--margins 0,0.05,0.1,0.15] [--part test|val] [--committed]
                                     [--limit N] [--json out.json]

Not a test: the pair detector takes 3-5 minutes over the 25,052 frames (and about 2 to
train the five fold detectors).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

BLOCKS = 5


class _Replay:
    """The detector the tracker sees in a replay: the fold detector of the current frame
    (its cut and clustering); ``predict`` is never called."""

    def __init__(self):
        self.det = None

    def predict(self, *a, **k):
        raise AssertionError("a replay observes stored detections")

    def cut(self, T=None):
        return self.det.cut(T)

    def groups_from_affinity(self, A, T=None):
        return self.det.groups_from_affinity(A, T=T)


def stretches(frames, blocks, n_ann):
    """For each tracked frame, the block (0..blocks-1) of the next annotated frame at or
    after it (the last block for frames after the last annotated one)."""
    from ospace_lib.datasets import sequential_folds

    edges = [f["test"] for f in sequential_folds(n_ann, blocks)]
    block_of_ann = np.empty(n_ann, dtype=int)
    for b, sl in enumerate(edges):
        block_of_ann[sl] = b
    out = np.empty(len(frames), dtype=int)
    nxt = n_ann - 1
    q_ann = n_ann
    for q in range(len(frames) - 1, -1, -1):
        if frames[q].annotated:
            q_ann -= 1
            nxt = q_ann
        out[q] = block_of_ann[nxt]
    return out


def fold_detectors(seed=0):
    """The five put-forward pair detectors of the cv5 folds."""
    from ospace_lib import load_dataset
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments.beyond import ALL_DATASETS, _pair_training

    data = {n: load_dataset(n) for n in ALL_DATASETS}
    cache = FeatureCache()
    return [AffinityDetector(seed=seed).fit(*_pair_training(data, cp_split=f"cv5-fold{k}"), cache=cache)
            for k in range(1, BLOCKS + 1)]


def runs(frames, block, part, n_ann):
    """The (fold, frame indices) runs of ``part``: each fold's stretch, in time order."""
    from ospace_lib.datasets import sequential_folds

    folds = sequential_folds(n_ann, BLOCKS)
    edges = [f["test"] for f in folds]
    out = []
    for k, f in enumerate(folds):
        sl = f[part]
        b = [i for i, e in enumerate(edges) if e == sl][0]
        out.append((k, np.flatnonzero(block == b)))
    return out


def detect(det, f):
    """(affinity or None, groups as id tuples) of one frame."""
    ids = [int(i) for i in f.ids]
    if f.n_people < 2:
        return np.eye(f.n_people), []
    d = det.predict(f.xy, f.yaw)
    return d.extras.get("affinity"), [tuple(sorted(ids[p] for p in g)) for g in d.groups]


def replay(frames, idx, dets, stored, T, smooth, memory, margin, one_tracker):
    """Tracked frames of the runs ``idx`` [(fold, frame indices)], in order: one tracker
    through all of them (``one_tracker``: the runs follow each other in time), or a
    fresh one for each."""
    from ospace_lib.tracking import GroupTracker

    proxy = _Replay()
    out = {}
    tr = GroupTracker(proxy, smooth=smooth, memory=memory, margin=margin, T=T)
    for k, qs in idx:
        if not one_tracker:
            tr = GroupTracker(proxy, smooth=smooth, memory=memory, margin=margin, T=T)
        proxy.det = dets[k]
        for q in qs:
            A, groups = stored[k][q]
            f = frames[q]
            if A is not None and (margin or T != "2/3"):
                out[k, q] = tr.observe_affinity(f.timestamp, f.ids, A)
            else:
                out[k, q] = tr.observe(f.timestamp, f.ids, groups)
    return out


def flickers(frames, groups):
    """(wrong annotated frames, of them one-frame flickers, of them the same answer for 15 frames before)."""
    wrong = flick = stuck = 0
    for q, f in enumerate(frames):
        if not f.annotated or q == 0 or q + 1 >= len(frames) or q not in groups or q - 1 not in groups \
                or q + 1 not in groups:
            continue
        d = sorted(groups[q])
        if d == sorted(tuple(sorted(g)) for g in f.groups):
            continue
        wrong += 1
        if sorted(groups[q - 1]) == sorted(groups[q + 1]) != d:
            flick += 1
        if all(q - k in groups and sorted(groups[q - k]) == d for k in range(1, min(q, 15) + 1)):
            stuck += 1
    return wrong, flick, stuck


def main():
    import ospace_lib
    from ospace_lib import load_dataset
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.metrics import score_both
    from ospace_lib.tracking import id_switches

    ap = argparse.ArgumentParser()
    ap.add_argument("--methods", default="gcff,affinity")
    ap.add_argument("--smooth", default="0,3,5,9")
    ap.add_argument("--memory", default="0,15,45")
    ap.add_argument("--margins", default="0,0.05,0.1,0.15")
    ap.add_argument("--part", choices=["test", "val"], default="test")
    ap.add_argument("--committed", action="store_true", help="the committed pair detector everywhere (in-sample)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N tracked frames")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    ds = load_dataset("CocktailParty", annotated_only=False)
    frames = ds.frames[: args.limit] if args.limit else ds.frames
    minutes = (frames[-1].timestamp - frames[0].timestamp) / 60e6  # microseconds
    n_ann = sum(f.annotated for f in frames)
    block = stretches(frames, BLOCKS, n_ann)
    print(f"Cocktail Party: {len(frames)} tracked frames, {minutes:.1f} min, {n_ann} annotated; "
          f"{args.part} blocks")
    rows = []
    for method in args.methods.split(","):
        t = time.perf_counter()
        if method == "gcff":
            dets = [GCFF.for_dataset(ds)] * BLOCKS
            how = "GCFF, the dataset's published setting"
        elif args.committed:
            dets = [ospace_lib.pretrained(method)] * BLOCKS
            how = f"the committed {method!r} detector (in-sample)"
        elif method == "affinity":
            dets = fold_detectors()
            how = f"five fold detectors, each on its own {args.part} stretch (trained in {time.perf_counter() - t:.0f} s)"
        else:
            raise SystemExit(f"unknown method {method!r}: gcff or affinity")
        idx = runs(frames, block, args.part, n_ann)
        t = time.perf_counter()
        stored = {k: {q: detect(dets[k], frames[q]) for q in qs} for k, qs in idx}
        sec = time.perf_counter() - t
        has_aff = all(A is not None for k in stored for A, _ in stored[k].values())
        plain = {q: g for k in stored for q, (_, g) in stored[k].items()}
        w, fl, st = flickers(frames, plain)
        print(f"\n{method}: {how}; detected in {sec:.0f} s; T=2/3 wrong on {w} annotated frames, {fl} of them "
              f"one-frame flickers, {st} the same answer for the second before")
        print(f"{'smooth':>7}{'margin':>8}{'memory':>8}{'switches/min':>14}{'formed/min':>12}{'F1 2/3':>9}{'F1 1':>8}")
        margins = [float(m) for m in args.margins.split(",")] if has_aff else [0.0]
        for smooth in map(int, args.smooth.split(",")):
            for margin in margins:
                if smooth and margin:
                    continue  # one causal filter at a time
                for memory in map(int, args.memory.split(",")):
                    Ts = ("2/3", "1") if has_aff else ("2/3",)
                    tracked = {T: replay(frames, idx, dets, stored, T, smooth, memory, margin, args.part == "test")
                               for T in Ts}
                    f1 = {}
                    for T in ("2/3", "1"):  # GCFF has one answer for both T: scored at each
                        got = tracked[T if T in tracked else "2/3"]
                        per = []
                        for k, qs in idx:
                            ann = [q for q in qs if frames[q].annotated]
                            per.append(score_both([frames[q].groups for q in ann],
                                                  [got[k, q].member_groups for q in ann])[f"T={T}"].f1)
                        f1[T] = float(np.mean(per))
                    if args.part == "test":
                        main_t = [tracked["2/3"][k, q] for k, qs in idx for q in qs]
                        sw = id_switches(main_t) / minutes
                        formed = sum(e["type"] == "formed" for fr in main_t for e in fr.events) / minutes
                    else:
                        sw = formed = float("nan")
                    rows.append({"method": method, "part": args.part, "committed": args.committed,
                                 "smooth": smooth, "margin": margin, "memory": memory, "switches_per_min": sw,
                                 "formed_per_min": formed, "f1": f1, "wrong": w, "flickers": fl, "stuck": st})
                    print(f"{smooth:>7}{margin:>8.2f}{memory:>8}{sw:>14.1f}{formed:>12.1f}{f1['2/3']:>9.3f}"
                          f"{f1['1']:>8.3f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
