"""Time per frame in a crowd, on one core: GCFF, the pair detector and the heatmap detector.

A robot sees tens to hundreds of people and must answer at its tracker's rate (15 Hz).
Seeded synthetic crowds (:func:`ospace_lib.neighbourhoods.synthetic_crowd`: groups of 2
to 5 and people alone, group centres ``--spacing`` metres apart: 2.5 dense, 4 sparse)
of 6 to 200 people; each detector's median time per frame, and the exponent of the
cost's growth (the slope of log time against log people, fitted from 25 people up).

Targets for the pair detector put forward (``ospace_lib.pretrained("affinity")``), one
core: at most 3 ms at 6 people, 20 ms at 50, 66 ms at 100. The heatmap detector
(``pretrained("anyroom")``) has 25 slots and a 16 m canvas: it refuses larger crowds
(the table says so). ``--unsplit`` also times GCFF and the pair detector on the whole
frame, as before the neighbourhood split (same groups, checked here on every frame).
``--online`` also times the pair detector with the label-free cut re-chosen on each frame
from the frames seen so far (:class:`ospace_lib.beyond.adapt.OnlineCalibration`, what
``GroupTracker(calibrate=True)`` runs): the scenes of a size fed to it in turn, each
timed; it reads every pair (no neighbourhood split). No target is set for it.

    python benchmarks/bench_crowd.py [--sizes 6,25,50,100,200] [--frames 5] [--unsplit] [--online]
                                     [--spacing 2.5,4] [--json out.json]

Times are CPU time of the one thread (``time.thread_time``), which other processes on
a shared machine disturb less than wall time; wall-clock medians are printed beside.
Exits non-zero when a target is missed.
"""

import os

# one thread everywhere, before numpy (or torch) is imported
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from _timing import loops_line  # noqa: E402

#: ms per frame, one core, for the pair detector: {people: target}
TARGETS = {6: 3.0, 50: 20.0, 100: 66.0}


def crowd(n, spacing, seed):
    from ospace_lib.neighbourhoods import synthetic_crowd

    xy, yaw, _ = synthetic_crowd(n, spacing=spacing, seed=seed)
    return xy, yaw


def time_detector(det, scenes, repeats=1):
    """(median CPU ms, median wall ms, the groups of each scene) over the scenes."""
    det.predict(*scenes[0])  # warm up
    cpu, wall, groups = [], [], []
    for xy, yaw in scenes:
        best_c = best_w = np.inf
        for _ in range(repeats):
            w0, c0 = time.perf_counter(), time.thread_time()
            d = det.predict(xy, yaw)
            best_c = min(best_c, time.thread_time() - c0)
            best_w = min(best_w, time.perf_counter() - w0)
        cpu.append(best_c * 1e3)
        wall.append(best_w * 1e3)
        groups.append(d.groups)
    return statistics.median(cpu), statistics.median(wall), groups


class _Online:
    """``predict`` for :func:`time_detector`: one :class:`OnlineCalibration` update of a
    frame (its rule carries on from the frames before)."""

    def __init__(self, det):
        from ospace_lib.beyond.adapt import OnlineCalibration

        self.online = OnlineCalibration(det)
        self.n = 0

    def predict(self, xy, yaw):
        from types import SimpleNamespace

        from ospace_lib.datasets import Frame

        self.n += 1
        frame = Frame(timestamp=self.n, ids=np.arange(len(xy)), xy=xy, yaw=yaw, check_units=False)
        return SimpleNamespace(groups=[g for g in self.online.update(frame) if len(g) >= 2])


def exponent(sizes, ms, low=25):
    """Slope of log(ms) against log(people), from ``low`` people up."""
    pts = [(np.log(p), np.log(t)) for p, t in zip(sizes, ms) if p >= low and t is not None and t > 0]
    if len(pts) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="6,12,25,50,100,150,200")
    ap.add_argument("--spacing", default="2.5,4", help="metres between group centres: 2.5 dense, 4 sparse")
    ap.add_argument("--frames", type=int, default=5, help="scenes (seeds) per size")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many runs a scene")
    ap.add_argument("--unsplit", action="store_true", help="also time the whole-frame computation")
    ap.add_argument("--unsplit-max", type=int, default=100, help="largest crowd timed unsplit (slow)")
    ap.add_argument("--online", action="store_true", help="also time OnlineCalibration (GroupTracker(calibrate=True))")
    ap.add_argument("--no-anyroom", action="store_true")
    ap.add_argument("--json", help="write the numbers here")
    args = ap.parse_args(argv)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass
    import ospace_lib
    from ospace_lib.baselines.gcff import GCFF

    sizes = [int(s) for s in args.sizes.split(",")]
    spacings = [float(s) for s in args.spacing.split(",")]
    dets = {"gcff": GCFF(stride=0.7, mdl=3.0), "affinity": ospace_lib.pretrained("affinity")}
    if args.unsplit:
        dets["gcff (whole frame)"] = GCFF(stride=0.7, mdl=3.0, split=False)
        unsplit = ospace_lib.pretrained("affinity")
        unsplit.split = False
        dets["affinity (whole frame)"] = unsplit
    if args.online:
        dets["affinity + online cut"] = _Online(ospace_lib.pretrained("affinity"))
    if not args.no_anyroom:
        dets["anyroom"] = ospace_lib.pretrained("anyroom")
    results = {}
    ok = True
    for spacing in spacings:
        print(f"\n## spacing {spacing} m between group centres, {args.frames} scenes a size, one core; {loops_line()}\n")
        print("| detector | " + " | ".join(f"{p} people" for p in sizes) + " | exponent |")
        print("|---|" + "---|" * (len(sizes) + 1))
        table = {}
        for name, det in dets.items():
            row, cells = [], []
            for p in sizes:
                if "whole frame" in name and p > args.unsplit_max:
                    row.append(None)
                    cells.append("-")
                    continue
                scenes = [crowd(p, spacing, seed) for seed in range(args.frames)]
                try:
                    cpu, wall, groups = time_detector(det, scenes, args.repeats)
                except ValueError as e:  # the heatmap detector's slots or canvas
                    row.append(None)
                    cells.append("refuses")
                    print(f"<!-- {name} at {p} people: {e} -->", file=sys.stderr)
                    continue
                table.setdefault("groups", {}).setdefault(name, {})[p] = groups
                row.append(cpu)
                cells.append(f"{cpu:.2f} ({wall:.1f})")
            ex = exponent(sizes, row)
            table[name] = {"ms": dict(zip(sizes, row)), "exponent": ex}
            print(f"| {name} | " + " | ".join(cells) + f" | {'-' if ex is None else f'{ex:.2f}'} |", flush=True)
        # the split must give the whole frame's groups
        g = table.get("groups", {})
        for a, b in (("gcff", "gcff (whole frame)"), ("affinity", "affinity (whole frame)")):
            if b in g:
                same = all(g[a][p] == g[b][p] for p in g[b])
                print(f"\n{a}: same groups as on the whole frame on every scene: {same}")
                ok &= same
        table.pop("groups", None)
        for p, target in TARGETS.items():
            got = table["affinity"]["ms"].get(p)
            if got is not None:
                met = got <= target
                ok &= met
                print(f"affinity at {p} people: {got:.2f} ms (target <= {target:g} ms) {'met' if met else 'MISSED'}")
        results[str(spacing)] = table
    print("\ncells: median CPU ms per frame (median wall ms); exponent: slope of log CPU ms vs log people, "
          "from 25 people up")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    print("OK" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
