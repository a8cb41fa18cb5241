"""The group tracker on Cocktail Party's dense tracks: id switches and F1 on annotated frames.

Cocktail Party's ``.mat`` holds 25,052 tracked frames at 15 Hz, every 75th annotated.
Each detector runs once on every frame (each T's decisions); the detections are then
replayed through :class:`ospace_lib.tracking.GroupTracker` (``observe``) with each
setting of its causal options:

* ``smooth`` (pair hysteresis over the last n frames: changes who is in which group);
* ``memory`` (a missing group keeps its id m frames: changes ids and events only).

For each: id switches per minute of tracks (a group's id changing while its members do
not, :func:`~ospace_lib.tracking.id_switches`), groups formed per minute, and F1 at
T=2/3 and T=1 on the 320 annotated frames. The issue's target: with smoothing, F1 not
below the per-frame detector's. Also printed, as a bound: of the annotated frames where
the per-frame detector is wrong, how many are one-frame flickers (the frames just before
and after agree with each other and not with it), which is all a causal filter of
memberships could fix without lag, and how many repeat the same wrong answer over the
whole second before.

    python benchmarks/bench_track.py [--methods gcff,affinity] [--smooth 0,3,5,9] [--memory 0,15,45]
                                     [--limit N] [--json out.json]

Not a test: the pair detector takes about 3-5 minutes over the 25,052 frames.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def detections(det, frames, T):
    """Each frame's groups (tuples of ids) from the detector tuned for T."""
    out = []
    for f in frames:
        if f.n_people < 2:
            out.append([])
            continue
        ids = [int(i) for i in f.ids]
        out.append([tuple(sorted(ids[p] for p in g)) for g in det.predict(f.xy, f.yaw, T=T).groups])
    return out


def replay(frames, groups, smooth, memory):
    from ospace_lib.tracking import GroupTracker

    class _Nothing:  # observe() never calls the detector
        def predict(self, *a, **k):
            raise AssertionError

    tr = GroupTracker(_Nothing(), smooth=smooth, memory=memory)
    return [tr.observe(f.timestamp, f.ids, g) for f, g in zip(frames, groups)]


def flickers(frames, groups):
    """(wrong annotated frames, of them one-frame flickers, of them the same answer for 15 frames before)."""
    wrong = flick = stuck = 0
    for q, f in enumerate(frames):
        if not f.annotated or q == 0 or q + 1 >= len(frames):
            continue
        d = sorted(groups[q])
        if d == sorted(tuple(sorted(g)) for g in f.groups):
            continue
        wrong += 1
        if sorted(groups[q - 1]) == sorted(groups[q + 1]) != d:
            flick += 1
        if all(sorted(groups[q - k]) == d for k in range(1, min(q, 15) + 1)):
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
    ap.add_argument("--limit", type=int, default=None, help="only the first N tracked frames")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    ds = load_dataset("CocktailParty", annotated_only=False)
    frames = ds.frames[: args.limit] if args.limit else ds.frames
    minutes = (frames[-1].timestamp - frames[0].timestamp) / 60e6  # microseconds
    ann = [q for q, f in enumerate(frames) if f.annotated]
    truth = [frames[q].groups for q in ann]
    rows = []
    print(f"Cocktail Party: {len(frames)} tracked frames, {minutes:.1f} min, {len(ann)} annotated")
    for method in args.methods.split(","):
        det = GCFF.for_dataset(ds) if method == "gcff" else ospace_lib.pretrained(method)
        t = time.perf_counter()
        per_T = {T: detections(det, frames, T) for T in (("2/3",) if method == "gcff" else ("2/3", "1"))}
        per_T.setdefault("1", per_T["2/3"])
        sec = time.perf_counter() - t
        w, fl, st = flickers(frames, per_T["2/3"])
        print(f"\n{method}: detected in {sec:.0f} s; T=2/3 wrong on {w} annotated frames, {fl} of them "
              f"one-frame flickers, {st} the same answer for the second before")
        print(f"{'smooth':>7}{'memory':>8}{'switches/min':>14}{'formed/min':>12}{'F1 2/3':>9}{'F1 1':>8}")
        for smooth in map(int, args.smooth.split(",")):
            for memory in map(int, args.memory.split(",")):
                tracked = {T: replay(frames, g, smooth, memory) for T, g in per_T.items()}
                f1 = {T: score_both(truth, [tracked[T][q].member_groups for q in ann])[f"T={T}"].f1 for T in tracked}
                main_t = tracked["2/3"]
                sw = id_switches(main_t) / minutes
                formed = sum(e["type"] == "formed" for fr in main_t for e in fr.events) / minutes
                rows.append({"method": method, "smooth": smooth, "memory": memory, "switches_per_min": sw,
                             "formed_per_min": formed, "f1": f1, "wrong": w, "flickers": fl, "stuck": st})
                print(f"{smooth:>7}{memory:>8}{sw:>14.1f}{formed:>12.1f}{f1['2/3']:>9.3f}{f1['1']:>8.3f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
