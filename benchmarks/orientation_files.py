"""Why the learned detectors score higher on the DS_utils Cocktail Party file than on the ``.mat``.

Cocktail Party comes in two files with the same people, positions and groups: the GCFF
``.mat`` and the DS_utils text file that DANTE's authors read. Their orientations differ,
and every learned detector gains on the DS_utils file while GCFF does not (the report's
fold tables). This script measures how the two files' orientations differ:

1. **How well each file's orientations face the group.** For every member of a
   conversational group (two or more), the angle between their orientation and the
   direction from them to their group's centre (the mean of the members' positions):
   the median, the share within 20 degrees and the share facing away (over 90 degrees).
   SALSA's head and body orientations and Coffee Break's (quantised) are printed beside,
   for scale.
2. **The two files against each other.** People matched frame by frame by position (an
   optimal assignment): how far apart the positions and the orientations are.
3. **Is the DS_utils orientation the ``.mat``'s, shifted or smoothed in time?** The
   ``.mat`` also holds the dense 15 Hz tracks. For each DS_utils frame, the ``.mat``
   orientation of each person circularly averaged over a window of the tracks around the
   nearest tracked frame (0 to 5 s each side), against the DS_utils orientation.
4. **What it does to the detectors**, read from ``reports/results.json``: the mean of the
   five folds (DANTE's protocol, each T on its own cut) on each file for GCFF, DANTE (ours)
   and the put-forward pair model.
5. **GCFF on each file over a grid of settings** (strides 0.5 to 1.0 m, label costs 1 to
   6 m²), every annotated frame: its published setting (0.7 m, 3 m²) and the best
   setting of each T in hindsight. A bound, not a result: it says whether the published
   setting, tuned on the ``.mat``, suits the other file's orientations.

Not a test: about two minutes on the 2-core CPU.

    python benchmarks/orientation_files.py [--json out.json]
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

MAT, TEXT = "CocktailParty", "dsutils/CocktailParty"
WINDOWS = (0, 7, 15, 37, 75)   # tracked frames each side (15 Hz): 0, 0.5, 1, 2.5, 5 s
STRIDES = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
MDLS = (1.0, 2.0, 3.0, 4.5, 6.0)


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a, dtype=float)))


def facing(ds) -> dict:
    """Angles (degrees) between each group member's orientation and the direction to
    their group's centre, summarised."""
    dev = []
    for f in ds.frames:
        lab = f.group_labels()
        for g in set(lab[lab >= 0].tolist()):
            m = np.flatnonzero(lab == g)
            if len(m) < 2:
                continue
            d = f.xy[m].mean(axis=0) - f.xy[m]
            dev.extend(np.abs(np.degrees(_wrap(f.yaw[m] - np.arctan2(d[:, 1], d[:, 0])))))
    dev = np.asarray(dev)
    return {"members": int(len(dev)), "median": float(np.median(dev)), "within 20": float(np.mean(dev <= 20)),
            "away": float(np.mean(dev > 90))}


def _matched(fa, fb):
    """Row indices of ``fa`` and ``fb`` matched by position (optimal assignment)."""
    from scipy.optimize import linear_sum_assignment

    cost = np.linalg.norm(fa.xy[:, None] - fb.xy[None], axis=-1)
    return linear_sum_assignment(cost)


def between(mat, text) -> dict:
    pos, yaw = [], []
    for fa, fb in zip(mat.frames, text.frames):
        r, c = _matched(fa, fb)
        pos.extend(np.linalg.norm(fa.xy[r] - fb.xy[c], axis=1))
        yaw.extend(np.abs(np.degrees(_wrap(fb.yaw[c] - fa.yaw[r]))))
    pos, yaw = np.asarray(pos), np.asarray(yaw)
    return {"people": int(len(pos)), "position median m": float(np.median(pos)), "position max m": float(pos.max()),
            "orientation median": float(np.median(yaw)), "orientation over 45": float(np.mean(yaw > 45)),
            "orientation over 90": float(np.mean(yaw > 90))}


def smoothed(text, dense) -> dict:
    """Median angle between the DS_utils orientation and the ``.mat`` track's orientation
    averaged over each window of :data:`WINDOWS`."""
    ts = np.array([float(f.timestamp) for f in dense.frames]) * 1e-6    # microseconds in the .mat
    out = {}
    for w in WINDOWS:
        err = []
        for fb in text.frames:
            k = int(np.argmin(np.abs(ts - float(fb.timestamp))))
            fa = dense.frames[k]
            r, c = _matched(fa, fb)
            for ra, cb in zip(r, c):
                pid, v = fa.ids[ra], 0j
                for g in dense.frames[max(0, k - w):k + w + 1]:
                    m = np.flatnonzero(g.ids == pid)
                    if len(m):
                        v += np.exp(1j * g.yaw[m[0]])
                err.append(abs(np.degrees(_wrap(fb.yaw[cb] - np.angle(v)))))
        out[f"{w / 15:.1f} s"] = float(np.median(err))
    return out


def detectors() -> dict:
    """Five-fold means (DANTE's protocol, each T on its own cut) on each file, from the
    committed report."""
    from ospace_lib.experiments.dante import fold_rows

    results = json.loads((ROOT / "reports" / "results.json").read_text())
    out = {}
    for label, protocol, file, per_fold in fold_rows(results):
        if protocol in ("DANTE's", "—") and label in ("GCFF", "DANTE (ours)", "pair model (put forward)"):
            out[f"{label}, {file}"] = [float(np.mean([f[t] for f in per_fold])) for t in (0, 1)]
    return out


def gcff_grid(ds) -> dict:
    """GCFF's F1 on every annotated frame of ``ds`` at the published setting and at the
    best setting of each T over :data:`STRIDES` x :data:`MDLS` (in hindsight)."""
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.metrics import score_both
    from ospace_lib.reference import FIXED_GCFF

    truth = [f.groups for f in ds.frames]
    table = {}
    for stride in STRIDES:
        for mdl in MDLS:
            s = score_both(truth, GCFF(stride=stride, mdl=mdl).predict_frames(ds))
            table[(stride, mdl)] = (s["T=2/3"].f1, s["T=1"].f1)
    out = {"published": list(table[(FIXED_GCFF["stride"], FIXED_GCFF["mdl"])])}
    for t, key in enumerate(("best at T=2/3", "best at T=1")):
        best = max(table, key=lambda k: table[k][t])
        out[key] = {"stride": best[0], "mdl": best[1], "f1": table[best][t]}
    return out


def main():
    from ospace_lib import load_dataset

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    warnings.filterwarnings("ignore", category=UserWarning)
    mat, text = load_dataset(MAT), load_dataset(TEXT)
    res = {"facing": {"Cocktail Party, .mat": facing(mat), "Cocktail Party, DS_utils": facing(text),
                      "SALSA, head": facing(load_dataset("SALSA")),
                      "SALSA, body": facing(load_dataset("SALSA", angle="body")),
                      "Coffee Break Seq1": facing(load_dataset("CoffeeBreak/Seq1")),
                      "Coffee Break Seq2": facing(load_dataset("CoffeeBreak/Seq2"))},
           "between": between(mat, text),
           "smoothed": smoothed(text, load_dataset(MAT, annotated_only=False)),
           "detectors": detectors(),
           "gcff": {".mat": gcff_grid(mat), "DS_utils": gcff_grid(text)}}

    print("## 1. Group members' orientation against the direction to their group's centre (degrees)\n")
    print("| file | members | median | within 20 | facing away (> 90) |")
    print("|---|---|---|---|---|")
    for k, v in res["facing"].items():
        print(f"| {k} | {v['members']} | {v['median']:.1f} | {v['within 20']:.1%} | {v['away']:.1%} |")
    b = res["between"]
    print(f"\n## 2. The two Cocktail Party files, {b['people']} people matched by position\n")
    print(f"positions: median {b['position median m']:.3f} m apart (at most {b['position max m']:.2f} m); "
          f"orientations: median {b['orientation median']:.1f} degrees apart, {b['orientation over 45']:.1%} "
          f"over 45, {b['orientation over 90']:.1%} over 90")
    print("\n## 3. The DS_utils orientation against the .mat track's, averaged over a window each side\n")
    print("| window | median angle apart |")
    print("|---|---|")
    for k, v in res["smoothed"].items():
        print(f"| {k} | {v:.1f} |")
    print("\n## 4. Five folds, DANTE's protocol, each T on its own cut (reports/results.json)\n")
    print("| detector, file | F1 T=2/3 / T=1 |")
    print("|---|---|")
    for k, v in res["detectors"].items():
        print(f"| {k} | {v[0]:.3f} / {v[1]:.3f} |")
    print("\n## 5. GCFF over its settings, every annotated frame (the best of each T in hindsight)\n")
    print("| file | published setting | best at T=2/3 | best at T=1 |")
    print("|---|---|---|---|")
    for k, v in res["gcff"].items():
        a, b = v["best at T=2/3"], v["best at T=1"]
        print(f"| {k} | {v['published'][0]:.3f} / {v['published'][1]:.3f} | {a['f1']:.3f} ({a['stride']} m, "
              f"{a['mdl']} m²) | {b['f1']:.3f} ({b['stride']} m, {b['mdl']} m²) |")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
