"""A new room, out of the box: the ``beyond-newroom-*`` runs of ``reproduce``.

For each of the four datasets the put-forward recipe is trained without its room
(leave one dataset out; Coffee Break's two sequences are one room and one set of
annotators, so they are left out together: :data:`~ospace_lib.experiments.beyond.LODO`),
then, on that dataset:

* ``beyond-newroom-zeroshot``: as trained (the cut tuned on the other datasets'
  validation frames);
* ``beyond-newroom-unlabelled``: calibrated from the room's frames without their labels
  (:meth:`AffinityDetector.calibrate <ospace_lib.beyond.affinity.AffinityDetector.calibrate>`,
  every annotated frame of the room, labels unread);
* ``beyond-newroom-k5``, ``-k10``, ``-k20``: adapted on the room's first k annotated
  frames (:meth:`AffinityDetector.adapt <ospace_lib.beyond.affinity.AffinityDetector.adapt>`);

and the baselines on the same frames: GCFF with one fixed setting for every room
(``gcff-newroom-fixed``, :data:`~ospace_lib.reference.FIXED_GCFF`), GCFF with the
dataset's published setting (``gcff-newroom-published``; tuned on that dataset by its
authors; SALSA has none), and GCFF with stride and mdl tuned on the same first k frames
(``gcff-newroom-k<k>`` for T=2/3, ``-T1`` tuned for T=1; :meth:`GCFF.tune
<ospace_lib.baselines.gcff.GCFF.tune>`, ties to the setting nearest the fixed one).

Every method is scored on the frames after the first :data:`FIRST` (split ``newroom``,
part ``test``): the same frames for every k and every method, none of them seen by any
adaptation. Zero-shot, label-free and fixed GCFF are also scored on all the room's frames
(split ``lodo``, part ``all``), the leave-one-dataset-out numbers.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["newroom_runs", "newroom_markdown", "newroom_figure", "KS", "FIRST", "DATASETS"]

#: The numbers of labelled frames adaptation gets.
KS = (5, 10, 20)
#: Scored frames: every annotated frame from this one on (the largest k).
FIRST = max(KS)
#: The datasets, in the report's order.
DATASETS = ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA")
SPLIT = "newroom"
LODO_SPLIT = "lodo"


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _slug(name):
    return name.replace("/", "-")


def newroom_runs(out: Path, entry, lodo: dict, data: dict, cache=None) -> list:
    """Run the protocol (see the module docstring) and return its results.json entries.

    Parameters
    ----------
    out : Path
        The report folder (prediction files go to ``out/preds``).
    entry : callable
        reproduce's entry maker: ``entry(name, method, dataset, split, part, slice, pred_file)``.
    lodo : dict
        ``{dataset name: AffinityDetector trained without that dataset's room}``.
    data : dict
        ``{dataset name: Dataset}``.
    cache : FeatureCache, optional
        Shared with the runs that trained the detectors (the frames' pair features).
    """
    from ..baselines.gcff import GCFF
    from ..predictions import write_predictions
    from ..reference import FIXED_GCFF

    entries = []
    test = ("test", slice(FIRST, None), SPLIT)
    every = ("all", slice(None), LODO_SPLIT)
    for name in DATASETS:
        if name not in lodo:
            continue
        t = time.time()
        ds, det = data[name], lodo[name]
        frames = ds.frames
        if len(frames) <= FIRST:
            _log(f"newroom: skip {name}: {len(frames)} annotated frames, need more than {FIRST}")
            continue

        def model(d, run, parts, extra=None):
            """Both T's predictions of every frame (one file each), scored on ``parts``."""
            probs = d.frame_probabilities(frames, cache)
            got = []
            for T, suffix in (("2/3", ""), ("1", "-T1")):
                pred = out / "preds" / f"{run}{suffix}-{_slug(name)}.jsonl"
                write_predictions(pred, frames, d.predict_frames(frames, T=T, probabilities=probs))
                for part, sl, split in parts:
                    e = entry(run + suffix, "model", name, split, part, sl, pred)
                    e.update({"tuned_for": f"T={T}", "threshold": d.thresholds_[T], **(extra or {})})
                    got.append(e)
            return got

        def gcff(g, run, parts, extra=None):
            pred = out / "preds" / f"{run}-{_slug(name)}.jsonl"
            write_predictions(pred, frames, g.predict_frames(frames))
            got = []
            for part, sl, split in parts:
                e = entry(run, "gcff", name, split, part, sl, pred)
                e.update({"params": {"stride": g.stride, "mdl": g.mdl}, **(extra or {})})
                got.append(e)
            return got

        entries += model(det, "beyond-newroom-zeroshot", [test, every])
        entries += model(det.calibrate(frames, cache=cache), "beyond-newroom-unlabelled", [test, every],
                         {"calibrated_on": [0, len(frames)]})
        for k in KS:
            entries += model(det.adapt(frames[:k], cache=cache), f"beyond-newroom-k{k}", [test],
                             {"adapted_on": [0, k], "k": k})
        fixed = GCFF(**FIXED_GCFF)
        entries += gcff(fixed, "gcff-newroom-fixed", [test, every])
        if ds.stride is not None:
            entries += gcff(GCFF.for_dataset(ds), "gcff-newroom-published", [test],
                            {"tuned_on": "the whole dataset, by its authors"})
        for k in KS:
            for T, suffix in (("2/3", ""), ("1", "-T1")):
                entries += gcff(fixed.tune(frames[:k], T=T), f"gcff-newroom-k{k}{suffix}", [test],
                                {"tuned_on": [0, k], "tuned_for": f"T={T}", "k": k})
        _log(f"newroom {name}: {time.time() - t:.0f} s")
    return entries


# ------------------------------------------------------------------------------ the report

def _rows(ex, find):
    """``{dataset: {method: (F1 T=2/3, F1 T=1)}}`` on the scored frames (None where absent)."""
    def model(name, d):
        a, b = find(ex, name=name, dataset=d, split=SPLIT), find(ex, name=name + "-T1", dataset=d, split=SPLIT)
        return (a["T=2/3"]["f1"], b["T=1"]["f1"]) if a and b else None

    def gcff(name, d, per_T=False):
        a = find(ex, name=name, dataset=d, split=SPLIT)
        b = find(ex, name=name + "-T1", dataset=d, split=SPLIT) if per_T else a
        return (a["T=2/3"]["f1"], b["T=1"]["f1"]) if a and b else None

    out = {}
    for d in DATASETS:
        r = {"zero-shot": model("beyond-newroom-zeroshot", d), "label-free": model("beyond-newroom-unlabelled", d)}
        for k in KS:
            r[f"k={k}"] = model(f"beyond-newroom-k{k}", d)
        r["GCFF fixed"] = gcff("gcff-newroom-fixed", d)
        r["GCFF published"] = gcff("gcff-newroom-published", d)
        for k in KS:
            r[f"GCFF k={k}"] = gcff(f"gcff-newroom-k{k}", d, per_T=True)
        if any(v is not None for v in r.values()):
            out[d] = r
    return out


def newroom_markdown(ex, find) -> list:
    """The report's new-room section, from results.json's entries alone."""
    rows = _rows(ex, find)
    if not rows:
        return []
    first = next(e for e in ex if e.get("split") == SPLIT)
    cols = ["zero-shot", "label-free"] + [f"k={k}" for k in KS] + ["GCFF fixed", "GCFF published"] + \
           [f"GCFF k={k}" for k in KS]
    lines = ["### A new room: trained without it, then zero-shot, label-free or adapted on its first k frames", "",
             f"Each dataset's room left out of training (Coffee Break's two sequences together); every method scored "
             f"on the frames after the first {FIRST} (the same frames for every k). *zero-shot*: as trained; "
             "*label-free*: cut chosen from the room's unlabelled frames (`det.calibrate`); *k=5/10/20*: "
             "`det.adapt` on the first k annotated frames; GCFF with the one fixed setting (Cocktail Party's "
             "0.7 m / 3.0 m²), with the dataset's published setting (tuned on that dataset by its authors; "
             "SALSA has none published), and tuned on the same first k frames (grid search, ties to the setting "
             "nearest the fixed one, tuned separately for each T). Cells: F1 T=2/3 / F1 T=1.", "",
             "| dataset | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    fmt = lambda v: "—" if v is None else f"{v[0]:.3f} / {v[1]:.3f}"
    for d, r in rows.items():
        lines.append(f"| {d} | " + " | ".join(fmt(r[c]) for c in cols) + " |")
    means = []
    for c in cols:
        vals = [r[c] for r in rows.values()]
        means.append(None if any(v is None for v in vals) else (sum(v[0] for v in vals) / len(vals),
                                                                 sum(v[1] for v in vals) / len(vals)))
    lines.append("| mean | " + " | ".join(fmt(v) for v in means) + " |")
    ok = all(r["k=10"] and r["GCFF k=10"] and r["k=10"][0] >= r["GCFF k=10"][0] and r["k=10"][1] >= r["GCFF k=10"][1]
             for r in rows.values())
    miss = [f"{d} T={T}" for d, r in rows.items() for i, T in enumerate(("2/3", "1"))
            if r["k=10"] and r["GCFF k=10"] and r["k=10"][i] < r["GCFF k=10"][i]]
    lines += ["", "Target: adapted on 10 frames at least GCFF tuned on the same 10 frames, on every dataset at both T -> "
              + ("met." if ok else f"not met ({', '.join(miss)})."),
              f"(Scored frames: {first['frames'][0]}: onwards of each dataset; the figure is `figures/newroom.png`.)", ""]
    # leave one dataset out, every frame
    lines += ["### Leave one dataset out, every frame: zero-shot and label-free beside GCFF with one fixed setting", "",
              "| left out | zero-shot T=2/3 | zero-shot T=1 | label-free T=2/3 | label-free T=1 | GCFF fixed T=2/3 | "
              "GCFF fixed T=1 |", "|---|---|---|---|---|---|---|"]
    got = []
    for d in DATASETS:
        z = (find(ex, name="beyond-newroom-zeroshot", dataset=d, split=LODO_SPLIT),
             find(ex, name="beyond-newroom-zeroshot-T1", dataset=d, split=LODO_SPLIT))
        u = (find(ex, name="beyond-newroom-unlabelled", dataset=d, split=LODO_SPLIT),
             find(ex, name="beyond-newroom-unlabelled-T1", dataset=d, split=LODO_SPLIT))
        g = find(ex, name="gcff-newroom-fixed", dataset=d, split=LODO_SPLIT)
        if all(z) and all(u) and g:
            v = (z[0]["T=2/3"]["f1"], z[1]["T=1"]["f1"], u[0]["T=2/3"]["f1"], u[1]["T=1"]["f1"],
                 g["T=2/3"]["f1"], g["T=1"]["f1"])
            got.append(v)
            lines.append(f"| {d} | " + " | ".join(f"{x:.3f}" for x in v) + " |")
    if got:
        m = [sum(v[i] for v in got) / len(got) for i in range(6)]
        lines.append("| mean | " + " | ".join(f"{x:.3f}" for x in m) + " |")
        met = lambda a, b: "met" if m[a] >= m[4] and m[b] >= m[5] else "not met"
        lines += ["", f"Target: the zero-shot mean at least GCFF's with the fixed setting at both T: "
                  f"{m[0]:.3f} / {m[1]:.3f} against {m[4]:.3f} / {m[5]:.3f} -> {met(0, 1)} "
                  f"(label-free: {m[2]:.3f} / {m[3]:.3f} -> {met(2, 3)}).", ""]
    return lines


def newroom_figure(results: dict, path: Path) -> Path | None:
    """F1 against the number of labelled frames k (``figures/newroom.png``), from results.json."""
    from ..results import find

    ex = results["experiments"]
    rows = _rows(ex, find)
    if not rows:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(rows), figsize=(3.2 * len(rows), 6), sharex=True, squeeze=False)
    for c, (d, r) in enumerate(rows.items()):
        for i, T in enumerate(("2/3", "1")):
            ax = axes[i][c]
            xs = [0] + list(KS)
            ys = [r["zero-shot"]] + [r[f"k={k}"] for k in KS]
            if all(ys):
                ax.plot(xs, [y[i] for y in ys], "o-", color="C0", label="pair detector: zero-shot, adapted")
            if r["label-free"]:
                ax.plot([0], [r["label-free"][i]], "*", ms=12, color="C2", label="pair detector: label-free")
            g = [r[f"GCFF k={k}"] for k in KS]
            if all(g):
                ax.plot(list(KS), [y[i] for y in g], "s--", color="C1", label="GCFF tuned on the k frames")
            if r["GCFF fixed"]:
                ax.axhline(r["GCFF fixed"][i], color="C1", ls=":", label="GCFF fixed setting")
            if r["GCFF published"]:
                ax.axhline(r["GCFF published"][i], color="C3", ls="-.", lw=1,
                           label="GCFF published (tuned on the dataset)")
            ax.set_title(f"{d}, T={T}", fontsize=9)
            ax.set_xticks(xs)
            ax.grid(alpha=0.3)
            if i == 1:
                ax.set_xlabel("labelled frames k")
            if c == 0:
                ax.set_ylabel(f"F1 (frames {FIRST}: on)")
    handles = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=3, fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
