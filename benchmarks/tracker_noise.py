"""Tracker noise over time: how much a causal average of the past frames wins back.

The report's robustness conditions perturb each annotated frame on its own, as if the
tracker's error were new in every frame. A robot's tracker runs at video rate, and what
it can do that one frame cannot is average what it saw over the last second. How much
that pays depends on how fast the tracker's error changes, so this script makes the
error a process in time and lets the detectors see causal averages.

* **Frames**: Cocktail Party's paper test frames (the last 32 annotated frames, the
  report's robustness frames) and, for each, the tracked frames before it in the
  ``.mat``'s 15 Hz tracks.
* **Noise**: for each person, each coordinate of the position and the orientation
  carry a stationary Gaussian AR(1) error of standard deviation ``--position`` metres and
  ``--orientation`` degrees (default 0.2 m and 30 degrees, the target's condition), with
  correlation time ``tau`` (``--taus`` in seconds; 0: a fresh error every tracked frame,
  the most a filter can gain). Seeded, ``--draws`` draws a setting.
* **Causal average** (:class:`ospace_lib.tracking.InputAverage`, what
  ``GroupTracker(average=W)`` runs before its detector): each person's position (mean) and
  orientation (circular mean) over the tracked frames of the last ``W`` that hold them
  (``--windows``, in tracked frames; 1 is the frame alone), never a later frame; then the
  detector runs on that one averaged frame.
* **Detectors**: GCFF with the fixed setting (0.7 m / 3.0 m²) and the committed pair
  detector (``ospace_lib.pretrained("affinity")``), each with its decisions for each T.

Printed (F1 T=2/3 / T=1, means over draws): the clean frames, averaged and not (what the
average costs where there is no added noise: people move within the window), the report's
five per-frame draws of the same condition (the reference), then every (tau, W). The
per-frame target (at most 0.05 lost at 0.2 m / 30 degrees) is about single frames; a
row with W > 1 reads the past and is reported beside it, as its own row.

``--folds``: without added noise, does the average help on the tracker's own error? The
five sequential folds (``cv5``, the ``.mat``): the put-forward recipe trained for each
fold, then GCFF fixed and the fold's detector on Cocktail Party's annotated frames as they
are and averaged over each window, F1 on the validation and test blocks (means of the
five folds). Validation chooses; test is printed beside it.

    python benchmarks/tracker_noise.py [--taus 0,1,3] [--windows 1,8,15,30] [--draws 5] [--folds] [--json out.json]

Not a test: about a minute and a half on one core with 20 draws; ``--folds`` a minute more.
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

RATE = 15.0   # Cocktail Party's tracked frames a second


def ar1_noise(rng, steps: int, people: int, sigmas, tau: float) -> np.ndarray:
    """``(steps, people, len(sigmas))`` stationary AR(1) errors: standard deviation
    ``sigmas[c]`` in each column, correlation ``exp(-1 / (RATE tau))`` from one tracked frame
    to the next (``tau`` = 0: independent)."""
    sig = np.asarray(sigmas, dtype=float)
    z = rng.normal(0.0, 1.0, (steps, people, len(sig)))
    if tau <= 0:
        return z * sig
    rho = np.exp(-1.0 / (RATE * tau))
    e = np.empty_like(z)
    e[0] = z[0]
    for t in range(1, steps):
        e[t] = rho * e[t - 1] + np.sqrt(1.0 - rho * rho) * z[t]
    return e * sig


def averaged_frame(frame, dense, at: int, window: int, noise=None, start: int = 0, column=None):
    """``frame`` (annotated, ``dense[at]``) as :class:`~ospace_lib.tracking.InputAverage` of
    window ``window`` gives it, fed the tracked frames ``dense[at - window + 1 .. at]``, each
    with ``noise[k - start, column[id]]`` added (metres, metres, radians), if given."""
    from ospace_lib.datasets import Frame
    from ospace_lib.tracking import InputAverage

    avg = InputAverage(window)
    for k in range(max(0, at - window + 1), at + 1):
        g = dense[k]
        xy, yaw = g.xy, g.yaw
        if noise is not None and g.n_people:
            e = noise[k - start, [column[int(p)] for p in g.ids]]
            xy, yaw = xy + e[:, :2], yaw + e[:, 2]
        xy, yaw = avg.update(g.ids, xy, yaw, where=f"tracked frame {k}")
    assert np.array_equal(g.ids, frame.ids), "the annotated frame is the last one fed"
    return Frame(timestamp=frame.timestamp, ids=frame.ids, xy=xy, yaw=yaw, groups=frame.groups, check_units=False)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--position", type=float, default=0.2)
    ap.add_argument("--orientation", type=float, default=30.0)
    ap.add_argument("--taus", default="0,1,3")
    ap.add_argument("--windows", default="1,8,15,30")
    ap.add_argument("--draws", type=int, default=5)
    ap.add_argument("--folds", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.datasets import load_dataset, seq_split
    from ospace_lib.experiments.robustness import perturbed_sets
    from ospace_lib.metrics import score_both
    from ospace_lib.reference import FIXED_GCFF
    from ospace_lib.registry import WEIGHTS, load

    warnings.filterwarnings("ignore", category=UserWarning)
    taus = [float(x) for x in args.taus.split(",")]
    windows = [int(x) for x in args.windows.split(",")]
    cp = load_dataset("CocktailParty")
    test = list(cp.frames[seq_split(len(cp))["test"]])
    dense = load_dataset("CocktailParty", annotated_only=False).frames
    where = {f.timestamp: k for k, f in enumerate(dense) if f.annotated}
    at = [where[f.timestamp] for f in test]
    start, stop = min(at) - max(windows) + 1, max(at) + 1
    ids = sorted({int(i) for k in range(start, stop) for i in dense[k].ids})
    column = {pid: c for c, pid in enumerate(ids)}
    detectors = {"GCFF fixed": GCFF(**FIXED_GCFF), "pair detector": load(WEIGHTS["affinity"].path)}
    sigmas = (args.position, args.position, np.radians(args.orientation))

    def score(frames_sets, which=None):
        """``{detector: [mean F1 T=2/3, mean F1 T=1]}`` over the draws."""
        out = {}
        for name, det in (which or detectors).items():
            rows = []
            for frames in frames_sets:
                truth = [f.groups for f in frames]
                rows.append([score_both(truth, det.predict_frames(frames, T=T))[f"T={T}"].f1 for T in ("2/3", "1")])
            out[name] = np.mean(rows, axis=0).tolist()
        return out

    results = {"clean": {}, "noisy": {}}
    print(f"Cocktail Party's {len(test)} paper test frames; noise {args.position} m / {args.orientation:g} degrees; "
          f"{args.draws} draws; F1 T=2/3 / T=1\n")
    print("| added noise | tau (s) | window (frames) | " + " | ".join(detectors) + " |")
    print("|---|---|---|" + "---|" * len(detectors))

    def line(noise, tau, w, row):
        print(f"| {noise} | {tau} | {w} | " + " | ".join(f"{a:.3f} / {b:.3f}" for a, b in row.values()) + " |",
              flush=True)

    for w in windows:
        row = score([[averaged_frame(f, dense, a, w) for f, a in zip(test, at)]])
        results["clean"][w] = row
        line("none", "-", w, row)
    report = perturbed_sets(test, conditions=((args.position, args.orientation, 0.0),), draws=args.draws)
    # the report's draws come from default_rng([0, condition index, draw]) with the report's
    # condition index; these are the same kind of draws, not the same numbers
    row = score(next(iter(report.values())))
    results["per-frame draws"] = row
    line("per frame, independent", "-", 1, row)
    for ti, tau in enumerate(taus):
        sets = {w: [] for w in windows}
        for d in range(args.draws):
            rng = np.random.default_rng([7, ti, d])
            noise = ar1_noise(rng, stop - start, len(ids), sigmas, tau)
            for w in windows:
                sets[w].append([averaged_frame(f, dense, a, w, noise, start, column) for f, a in zip(test, at)])
        for w in windows:
            row = score(sets[w])
            results["noisy"][f"{tau}/{w}"] = row
            line("AR(1)", f"{tau:g}", w, row)
    if args.folds:
        results["folds"] = fold_rows(dense, where, windows, score)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


def fold_rows(dense, where, windows, score) -> dict:
    """``--folds``: ``{"detector/W": {"validation": [..], "test": [..]}}``, means of the five folds."""
    from _folds import fold_data

    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.reference import FIXED_GCFF

    data, cp, _ = fold_data("CocktailParty")
    frames = {w: (cp.frames if w == 1 else [averaged_frame(f, dense, where[f.timestamp], w) for f in cp.frames])
              for w in windows}
    cache = FeatureCache()
    got = {}
    for k in range(1, 6):
        split = f"cv5-fold{k}"
        p = split_parts(len(cp), split)
        det = AffinityDetector().fit(*B._pair_training(data, cp_split=split), cache=cache)
        for name, d in (("GCFF fixed", GCFF(**FIXED_GCFF)), ("pair detector", det)):
            for w in windows:
                for part in ("val", "test"):
                    row = score([part_frames(frames[w], p[part])], {name: d})[name]
                    got.setdefault(f"{name}/{w}", {}).setdefault(part, []).append(row)
        print(f"fold {k} done", file=sys.stderr, flush=True)
    print("\nwithout added noise, the five folds (cv5, .mat), F1 T=2/3 / T=1, fold means\n")
    print("| detector | window (frames) | validation | test |")
    print("|---|---|---|---|")
    out = {}
    for key, parts in got.items():
        out[key] = {("validation" if part == "val" else part): np.mean(v, axis=0).tolist() for part, v in parts.items()}
        name, w = key.split("/")
        v, t = out[key]["validation"], out[key]["test"]
        print(f"| {name} | {w} | {v[0]:.3f} / {v[1]:.3f} | {t[0]:.3f} / {t[1]:.3f} |", flush=True)
    return out


if __name__ == "__main__":
    sys.exit(main())
