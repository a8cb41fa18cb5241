"""Robustness to perception: F1 when the tracker is worse than the annotation (``reproduce``).

A robot's tracker places people less well than a dataset's annotators. Each condition
perturbs Cocktail Party's paper test frames (the last 32, :func:`~ospace_lib.datasets.seq_split`)
with :func:`~ospace_lib.beyond.scenes.perturb_frame`: Gaussian noise of sigma metres on
each coordinate of every position, Gaussian noise of sigma degrees on every orientation,
and each person dropped from the frame with some probability (they leave the true groups
too). Every condition is drawn :data:`DRAWS` times from seeded generators, the same
perturbed frames for every detector, and each draw is scored with the protocol's F1
(each detector with its decisions for that T); the report gives the mean over draws.

Detectors: GCFF (Cocktail Party's published setting, 0.7 m / 3.0 m², which is also the
fixed setting), the paper's o-space heatmap model in the version that runs in any room
(``ospace_lib.pretrained("anyroom")``) and the put-forward pair detector
(``ospace_lib.pretrained("affinity")``). The results go to results.json under
``"robustness"`` (perturbed frames are not a dataset's frames, so they have no prediction
file to re-score) and to ``figures/robustness.png``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["CONDITIONS", "DRAWS", "robustness_runs", "robustness_markdown", "robustness_figure", "perturbed_sets"]

#: Draws of each condition.
DRAWS = 5
#: The conditions: (position sigma m, orientation sigma degrees, share of people dropped).
POSITION = (0.05, 0.1, 0.2, 0.3)
ORIENTATION = (15, 30, 45)
DROP = (0.1, 0.2, 0.3)
COMBINED = ((0.1, 15), (0.2, 30), (0.3, 45))
CONDITIONS = ((0.0, 0, 0.0),) + tuple((s, 0, 0.0) for s in POSITION) + tuple((0.0, a, 0.0) for a in ORIENTATION) \
    + tuple((0.0, 0, d) for d in DROP) + tuple((s, a, 0.0) for s, a in COMBINED)
#: The headline condition of the target (at most 0.05 F1 lost, less than GCFF).
HEADLINE = (0.2, 30, 0.0)


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def perturbed_sets(frames, conditions=CONDITIONS, draws: int = DRAWS, seed: int = 0) -> dict:
    """``{condition: [frames of draw 0, frames of draw 1, ...]}``, each draw from its own
    generator ``default_rng([seed, condition index, draw])`` (the clean condition: the
    frames themselves, once)."""
    from ..beyond.scenes import perturb_frame

    out = {}
    for c, (s, a, d) in enumerate(conditions):
        if s == 0 and a == 0 and d == 0:
            out[(s, a, d)] = [list(frames)]
            continue
        sets = []
        for k in range(draws):
            rng = np.random.default_rng([seed, c, k])
            sets.append([perturb_frame(f, rng, s, np.radians(a), d) for f in frames])
        out[(s, a, d)] = sets
    return out


def robustness_runs(detectors: dict | None = None, frames=None, seed: int = 0, draws: int = DRAWS) -> dict:
    """F1 under every condition for each detector (see the module docstring).

    Parameters
    ----------
    detectors : dict, optional
        ``{label: Detector}``; default GCFF, the anyroom heatmap model and the put-forward detector.
    frames : sequence of Frame, optional
        Default: Cocktail Party's paper test frames.

    Returns
    -------
    dict
        ``{"frames": [a, b], "draws": n, "detectors": [...], "conditions": [{"position": s,
        "orientation_deg": a, "drop": d, "f1": {label: {"T=2/3": mean, "T=1": mean}},
        "sd": {...}}]}``.
    """
    from ..datasets import load_dataset, seq_split
    from ..metrics import score_both

    span = None
    if frames is None:
        cp = load_dataset("CocktailParty")
        sl = seq_split(len(cp))["test"]
        frames = cp.frames[sl]
        span = [sl.start, sl.stop]
    if detectors is None:
        from ..baselines.gcff import GCFF
        from ..reference import FIXED_GCFF
        from ..registry import WEIGHTS, load

        # the files as they are (reproduce has just rewritten them; the registry's SHA-256
        # may not be updated yet)
        detectors = {"GCFF": GCFF(**FIXED_GCFF), "paper's model (anyroom)": load(WEIGHTS["anyroom"].path),
                     "pair detector (put forward)": load(WEIGHTS["affinity"].path)}
    t = time.time()
    sets = perturbed_sets(frames, seed=seed, draws=draws)
    rows = []
    for (s, a, d), draws_ in sets.items():
        f1 = {name: {"T=2/3": [], "T=1": []} for name in detectors}
        for fr in draws_:
            truth = [f.groups for f in fr]
            for name, det in detectors.items():
                for T in ("2/3", "1"):
                    got = det.predict_frames(fr, T=T)
                    f1[name][f"T={T}"].append(score_both(truth, got)[f"T={T}"].f1)
        rows.append({"position": s, "orientation_deg": a, "drop": d, "draws": len(draws_),
                     "f1": {n: {T: float(np.mean(v)) for T, v in x.items()} for n, x in f1.items()},
                     "sd": {n: {T: float(np.std(v)) for T, v in x.items()} for n, x in f1.items()}})
    _log(f"robustness: {len(sets)} conditions x {draws} draws, {len(detectors)} detectors in {time.time() - t:.0f} s")
    return {"frames": span, "draws": draws, "seed": seed, "detectors": list(detectors), "conditions": rows}


def _find(rob, s, a, d):
    for r in rob["conditions"]:
        if (r["position"], r["orientation_deg"], r["drop"]) == (s, a, d):
            return r
    return None


def robustness_markdown(rob: dict | None) -> list:
    """The report's robustness section, from results.json's ``"robustness"``."""
    if not rob or not rob.get("conditions"):
        return []
    dets = rob["detectors"]
    span = rob.get("frames")
    where = f"frames {span[0]}:{span[1]}" if span else "the frames given"
    lines = ["## Robustness to perception (Cocktail Party's paper test frames)", "",
             f"Perturbed copies of {where}: Gaussian noise on every coordinate (sigma, m) and orientation (sigma, "
             f"degrees), people dropped at random (they leave the true groups too); the mean F1 of {rob['draws']} "
             "seeded draws, each detector with its decisions for that T. Cells: F1 T=2/3 / F1 T=1.", "",
             "| position sigma (m) | orientation sigma (°) | dropped | " + " | ".join(dets) + " |",
             "|---|---|---|" + "---|" * len(dets)]
    for r in rob["conditions"]:
        lines.append(f"| {r['position']:g} | {r['orientation_deg']:g} | {100 * r['drop']:.0f} % | "
                     + " | ".join(f"{r['f1'][n]['T=2/3']:.3f} / {r['f1'][n]['T=1']:.3f}" for n in dets) + " |")
    clean, head = _find(rob, 0.0, 0, 0.0), _find(rob, *HEADLINE)
    if clean and head and len(dets) >= 2:
        put, gcff = dets[-1], dets[0]
        loss = {n: clean["f1"][n]["T=2/3"] - head["f1"][n]["T=2/3"] for n in dets}
        ok = loss[put] <= 0.05 and loss[put] < loss[gcff]
        lines += ["", f"Target at {HEADLINE[0]} m and {HEADLINE[1]}° (T=2/3): the put-forward detector loses at most "
                  f"0.05 and less than GCFF. Measured: {put} {clean['f1'][put]['T=2/3']:.3f} -> "
                  f"{head['f1'][put]['T=2/3']:.3f} (-{loss[put]:.3f}), {gcff} {clean['f1'][gcff]['T=2/3']:.3f} -> "
                  f"{head['f1'][gcff]['T=2/3']:.3f} (-{loss[gcff]:.3f}) -> " + ("met." if ok else "not met.")]
    lines += ["", "(The figure is `figures/robustness.png`.)", ""]
    return lines


def robustness_figure(rob: dict | None, path: Path) -> Path | None:
    """F1 against each perturbation (``figures/robustness.png``), from results.json."""
    if not rob or not rob.get("conditions"):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dets = rob["detectors"]
    clean = _find(rob, 0.0, 0, 0.0)
    panels = [("position noise sigma (m)", [(0.0, 0, 0.0)] + [(s, 0, 0.0) for s in POSITION], lambda c: c[0]),
              ("orientation noise sigma (°)", [(0.0, 0, 0.0)] + [(0.0, a, 0.0) for a in ORIENTATION], lambda c: c[1]),
              ("people dropped (%)", [(0.0, 0, 0.0)] + [(0.0, 0, d) for d in DROP], lambda c: 100 * c[2]),
              ("both noises (m, °)", [(0.0, 0, 0.0)] + [(s, a, 0.0) for s, a in COMBINED], lambda c: c[0])]
    fig, axes = plt.subplots(2, 4, figsize=(13, 6), sharey="row")
    for i, T in enumerate(("T=2/3", "T=1")):
        for j, (label, conds, x) in enumerate(panels):
            ax = axes[i][j]
            got = [(c, _find(rob, *c)) for c in conds]
            got = [(c, r) for c, r in got if r]
            for k, n in enumerate(dets):
                ax.errorbar([x(c) for c, _ in got], [r["f1"][n][T] for _, r in got],
                            yerr=[r["sd"][n][T] for _, r in got], marker="o", capsize=2, color=f"C{k}", label=n)
            if j == 3:
                ax.set_xticks([x(c) for c, _ in got])
                ax.set_xticklabels([f"{c[0]:g}/{c[1]:g}" for c, _ in got])
            ax.set_title(f"{label}, {T}", fontsize=9)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel("F1")
            if i == 1:
                ax.set_xlabel(label)
    if clean:
        axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
