"""``python -m ospace_lib reproduce``: every experiment, written to ``reports/``.

Each experiment writes its predictions for every annotated frame of its dataset to
``reports/preds/<name>.jsonl`` (the format of ``predict``), and each scored part is an
entry of ``reports/results.json``; ``reports/results.md`` is made from that file only, so
every number in it can be re-scored with ``python -m ospace_lib score``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ..datasets import KNOWN_DATASETS, DatasetError, load_dataset
from ..predictions import score_prediction_file, write_predictions
from ..reference import PAPER_TEST_DROP, PAPER_VAL_F1, PUBLISHED_GCFF
# the results.json lookups and the paper's claims live in ospace_lib.results, which the lessons read too
from ..results import claims_markdown
from ..results import find as _find
from ..results import fmt_prf as _fmt

__all__ = ["reproduce", "render_markdown"]

#: GCFF's published scores over all annotated frames (datasets README), F1 at T=2/3, T=1.


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _slug(name: str) -> str:
    return name.replace("/", "-")


class _Entries:
    """Makes results.json entries: scores a written prediction file on some frames of a
    dataset (each dataset loaded once) and records the file relative to ``root``."""

    def __init__(self, root: Path):
        self.root = root
        self._datasets = {}

    def __call__(self, name, method, dataset, split, part, sl, pred_file: Path) -> dict:
        if dataset not in self._datasets:
            self._datasets[dataset] = load_dataset(dataset)
        rel = pred_file.relative_to(self.root) if pred_file.is_relative_to(self.root) else pred_file
        res = score_prediction_file(self._datasets[dataset], self.root / rel, sl)
        return {"name": name, "method": method, "dataset": dataset, "split": split, "part": part,
                "frames": res["frames"], "pred_file": str(rel), "T=2/3": res["T=2/3"], "T=1": res["T=1"]}


def _gcff(out: Path, entry: _Entries) -> list:
    from ..baselines.gcff import GCFF
    from .splits import split_parts

    entries = []
    for name in KNOWN_DATASETS:
        try:
            ds = load_dataset(name)
        except DatasetError as e:
            _log(f"skip {name}: {e}")
            continue
        if ds.stride is None:
            _log(f"skip GCFF on {name}: no published parameters (settings_gc.mat)")
            continue
        t = time.time()
        groups = GCFF.for_dataset(ds).predict_frames(ds.frames)
        pred = (out / "preds" / f"gcff-{_slug(name)}.jsonl")
        write_predictions(pred, ds.frames, groups)
        entries.append(entry("gcff", "gcff", name, "all", "all", slice(None), pred))
        parts = split_parts(len(ds), "seq80")
        for part in ("train", "val", "test"):
            sl = parts[part][0] if part == "train" else parts[part]
            entries.append(entry("gcff", "gcff", name, "seq80", part, sl, pred))
        if name == "CocktailParty":
            for k in range(1, 6):
                p = split_parts(len(ds), f"cv5-fold{k}")
                entries.append(entry("gcff", "gcff", name, f"cv5-fold{k}", "test", p["test"], pred))
        _log(f"GCFF {name}: {len(ds)} frames in {time.time() - t:.1f} s")
    return entries



#: For each model experiment: the decoder tuned for F1 at this T, and the suffix of its name.
TUNED = (("2/3", ""), ("1", "-T1"))


def _model_runs(out: Path, entry: _Entries, quick: bool, seed: int, figures: dict) -> list:
    """The paper's model, unweighted and weighted, on seq80; unweighted on the 5 folds."""
    from .splits import dataset_room_image, split_parts
    from ..train import TrainConfig, fit

    ds = load_dataset("CocktailParty")
    runs = [("paper-unweighted", "seq80", False), ("paper-weighted", "seq80", True)]
    runs += [("paper-unweighted", f"cv5-fold{k}", False) for k in range(1, 6)]
    entries = []
    for i, (name, split, weighted) in enumerate(runs, 1):
        t = time.time()
        parts = split_parts(len(ds), split)
        train = [f for sl in parts["train"] for f in ds.frames[sl]]
        val = ds.frames[parts["val"]]
        cfg = TrainConfig(D=ds.stride, weighted=weighted, seed=seed)
        if quick:
            cfg.epochs, cfg.patience = 3, 3
        _log(f"[{i}/{len(runs)}] {name} {split}: training on {len(train)} frames x 4 flips")
        det = fit(train, val, ds.extent, dataset_room_image(ds, train), cfg, progress=True, source=ds.name)
        hms, props = det.predict_outputs(ds.frames)
        if name == "paper-unweighted" and split == "seq80":
            figures["seq80"] = (det, hms)
        for T, suffix in TUNED:
            groups = det.decode_frames(ds.frames, hms, props, T)
            pred = out / "preds" / f"{name}{suffix}-{split}.jsonl"
            write_predictions(pred, ds.frames, groups)
            scored = ("train", "val", "test") if split == "seq80" else ("val", "test")
            for part in scored:
                sl = parts[part][0] if part == "train" else parts[part]
                e = entry(name + suffix, "model", "CocktailParty", split, part, sl, pred)
                e["tuned_for"] = f"T={T}"
                entries.append(e)
        _log(f"[{i}/{len(runs)}] {name} {split}: done in {time.time() - t:.0f} s "
             f"(stopped at epoch {len(det.history['train_loss'])}, best {det.history['best_epoch'] + 1})")
    return entries


def _paper_tables(ex) -> list:
    """Figures 7-9 of the paper as tables: each model's T=2/3 column from its T=2/3-tuned
    decoder and its T=1 column from its T=1-tuned one; GCFF beside them."""
    if not _find(ex, name="paper-unweighted", split="seq80"):
        return []
    lines = ["## The paper's experiments on Cocktail Party (sequential 80/10/10)", "",
             "Decoding parameters are tuned on the 32 validation frames, separately for each T: the T=2/3",
             "column comes from the experiment named `NAME`, the T=1 column from `NAME-T1`.", "",
             "| method | part | frames | T=2/3 P / R / F1 | T=1 P / R / F1 |", "|---|---|---|---|---|"]
    for name in ("paper-unweighted", "paper-weighted", "gcff"):
        for part in ("train", "val", "test"):
            a = _find(ex, name=name, split="seq80", part=part)
            b = _find(ex, name=name if name == "gcff" else name + "-T1", split="seq80", part=part)
            if a and b:
                lines.append(f"| {name} | {part} | {a['frames'][0]}:{a['frames'][1]} | {_fmt(a['T=2/3'])} | {_fmt(b['T=1'])} |")
    lines += ["", f"The paper reports validation F1 {PAPER_VAL_F1['T=2/3']:.2f} (T=2/3) and {PAPER_VAL_F1['T=1']:.2f} (T=1) "
              f"for its unweighted model, a test F1 about {100 * PAPER_TEST_DROP:.0f} % lower, and that weighting multi-group frames "
              "trades a little validation F1 for a little test F1.", ""]
    lines += claims_markdown(ex)
    folds = [(_find(ex, name="paper-unweighted", split=f"cv5-fold{k}", part="test"),
              _find(ex, name="paper-unweighted-T1", split=f"cv5-fold{k}", part="test"),
              _find(ex, name="gcff", split=f"cv5-fold{k}", part="test")) for k in range(1, 6)]
    if all(all(f) for f in folds):
        lines += ["## Five sequential folds (test fold k, validation next to it, the rest training)", "",
                  "| fold | test frames | model F1 T=2/3 | model F1 T=1 | GCFF F1 T=2/3 | GCFF F1 T=1 |",
                  "|---|---|---|---|---|---|"]
        for k, (a, b, g) in enumerate(folds, 1):
            lines.append(f"| {k} | {a['frames'][0]}:{a['frames'][1]} | {a['T=2/3']['f1']:.3f} | {b['T=1']['f1']:.3f} | "
                         f"{g['T=2/3']['f1']:.3f} | {g['T=1']['f1']:.3f} |")
        mean = lambda xs: sum(xs) / len(xs)
        lines.append(f"| mean | | {mean([a['T=2/3']['f1'] for a, _, _ in folds]):.3f} | "
                     f"{mean([b['T=1']['f1'] for _, b, _ in folds]):.3f} | "
                     f"{mean([g['T=2/3']['f1'] for _, _, g in folds]):.3f} | {mean([g['T=1']['f1'] for _, _, g in folds]):.3f} |")
        lines.append("")
    return lines


def render_markdown(results: dict) -> str:
    """The report, from ``results.json``'s content alone."""
    ex = results["experiments"]
    lines = ["# Results", "",
             "Every number below is read from `results.json`; each row names the prediction file and the",
             "frames scored, so `python -m ospace_lib score --data DATASET --pred FILE --frames A:B` gives it again.",
             ""]
    lines += ["## GCFF on every dataset with published parameters (all annotated frames)", "",
              "| dataset | frames | T=2/3 P / R / F1 | published | T=1 P / R / F1 | published |",
              "|---|---|---|---|---|---|"]
    for e in ex:
        if e["method"] == "gcff" and e["split"] == "all":
            pub = PUBLISHED_GCFF.get(e["dataset"])
            fmt = lambda s: f"{s['precision']:.3f} / {s['recall']:.3f} / {s['f1']:.3f}"
            pfmt = lambda t: " / ".join(f"{v:.3f}" for v in t) if t else "—"
            lines.append(f"| {e['dataset']} | {e['frames'][1] - e['frames'][0]} | {fmt(e['T=2/3'])} | "
                         f"{pfmt(pub and pub['T=2/3'])} | {fmt(e['T=1'])} | {pfmt(pub and pub['T=1'])} |")
    lines += [""] + _paper_tables(ex)
    from .beyond import beyond_markdown

    lines += beyond_markdown(ex, _find, _fmt)
    from .dante import dante_markdown

    lines += dante_markdown(ex)
    from .robustness import robustness_markdown

    lines += robustness_markdown(results.get("robustness"))
    lines += ["## Every scored part", "",
              "| method | split | part | frames | T=2/3 P / R / F1 | T=1 P / R / F1 | predictions |",
              "|---|---|---|---|---|---|---|"]
    for e in ex:
        if e["split"] != "all":
            fmt = _fmt
            lines.append(f"| {e['name']} | {e['split']} | {e['part']} | {e['frames'][0]}:{e['frames'][1]} | "
                         f"{fmt(e['T=2/3'])} | {fmt(e['T=1'])} | `{e['pred_file']}` |")
    return "\n".join(lines) + "\n"


def reproduce(out: Path = Path("reports"), quick: bool = False, root: Path | None = None, seed: int = 0,
              models: bool = True, beyond: bool = True, dante: bool = True) -> dict:
    """Run the experiments and write ``results.json``, ``results.md`` and ``preds/``.

    Prediction files are recorded relative to ``root`` (default: the working directory).
    Unless ``quick``, the beyond-the-paper runs also rebuild both committed detectors: in a
    clone of the repository they replace ``ospace_lib/pretrained/``'s files, wherever the
    command runs from; an installed package is never written into, and they go to
    ``out/pretrained/`` instead (:func:`~ospace_lib.experiments.beyond.rebuilt_detector_path`)."""
    root = Path.cwd() if root is None else Path(root)
    out = Path(out)
    if not out.is_absolute():
        out = root / out
    (out / "preds").mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    entry = _Entries(root)
    entries = _gcff(out, entry)
    figures = {}
    if models:
        entries += _model_runs(out, entry, quick, seed, figures)
    if beyond:
        from .beyond import beyond_runs

        entries += beyond_runs(out, entry, quick, seed)
    if dante:
        from .dante import dante_runs

        t = time.time()
        entries += dante_runs(out, entry, quick, seed)
        _log(f"DANTE, 2 files x 2 protocols x 5 folds: {time.time() - t:.0f} s")
    results = {"experiments": entries}
    if beyond:
        from .robustness import robustness_runs

        results["robustness"] = robustness_runs(seed=seed, draws=1 if quick else 5)
    # prediction files of experiments that no longer exist would only mislead
    written = {(root / e["pred_file"]).resolve() for e in entries}
    for stale in (out / "preds").glob("*.jsonl"):
        if stale.resolve() not in written:
            stale.unlink()
            _log(f"removed {stale.name}: no experiment writes it any more")
    from .figures import write_figures

    write_figures(results, figures, out / "figures")
    from .newroom import newroom_figure
    from .robustness import robustness_figure

    newroom_figure(results, out / "figures" / "newroom.png")
    robustness_figure(results.get("robustness"), out / "figures" / "robustness.png")
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    md = render_markdown(results)
    (out / "results.md").write_text(md)
    _log(f"wrote {out / 'results.json'} and results.md ({len(entries)} entries) in {time.time() - t0:.0f} s")
    print(md)
    return results
