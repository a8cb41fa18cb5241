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

from .datasets import KNOWN_DATASETS, DatasetError, load_dataset
from .predictions import score_prediction_file, write_predictions

__all__ = ["reproduce", "render_markdown", "PUBLISHED_GCFF"]

#: GCFF's published scores over all annotated frames (datasets README), F1 at T=2/3, T=1.
PUBLISHED_GCFF = {
    "CocktailParty": {"T=2/3": (0.840, 0.856, 0.848), "T=1": (0.634, 0.646, 0.640)},
    "CoffeeBreak/Seq1": {"T=2/3": (0.749, 0.793, 0.770), "T=1": (0.441, 0.461, 0.451)},
    "CoffeeBreak/Seq2": {"T=2/3": (0.913, 0.979, 0.944), "T=1": (0.711, 0.753, 0.731)},
}


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _slug(name: str) -> str:
    return name.replace("/", "-")


def _entry(name, method, dataset, split, part, sl, pred_file, root):
    ds = load_dataset(dataset)
    res = score_prediction_file(ds, root / pred_file, sl)
    return {"name": name, "method": method, "dataset": dataset, "split": split, "part": part,
            "frames": res["frames"], "pred_file": str(pred_file), "T=2/3": res["T=2/3"], "T=1": res["T=1"]}


def _gcff(out: Path, root: Path) -> list:
    from .baselines.gcff import GCFF
    from .experiments import split_parts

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
        groups = GCFF.for_dataset(ds).predict(ds.frames)
        pred = (out / "preds" / f"gcff-{_slug(name)}.jsonl")
        write_predictions(pred, ds.frames, groups)
        rel = pred.relative_to(root) if pred.is_relative_to(root) else pred
        entries.append(_entry("gcff", "gcff", name, "all", "all", slice(None), rel, root))
        if name == "CocktailParty":
            parts = split_parts(len(ds), "seq80")
            for part in ("train", "val", "test"):
                sl = parts[part][0] if part == "train" else parts[part]
                entries.append(_entry("gcff", "gcff", name, "seq80", part, sl, rel, root))
            for k in range(1, 6):
                p = split_parts(len(ds), f"cv5-fold{k}")
                entries.append(_entry("gcff", "gcff", name, f"cv5-fold{k}", "test", p["test"], rel, root))
        _log(f"GCFF {name}: {len(ds)} frames in {time.time() - t:.1f} s")
    return entries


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
    lines += ["", "## Cocktail Party, the paper's sequential 80/10/10 split and 5 sequential folds", "",
              "| method | split | part | frames | T=2/3 P / R / F1 | T=1 P / R / F1 | predictions |",
              "|---|---|---|---|---|---|---|"]
    for e in ex:
        if e["dataset"] == "CocktailParty" and e["split"] != "all":
            fmt = lambda s: f"{s['precision']:.3f} / {s['recall']:.3f} / {s['f1']:.3f}"
            lines.append(f"| {e['name']} | {e['split']} | {e['part']} | {e['frames'][0]}:{e['frames'][1]} | "
                         f"{fmt(e['T=2/3'])} | {fmt(e['T=1'])} | `{e['pred_file']}` |")
    return "\n".join(lines) + "\n"


def reproduce(out: Path = Path("reports"), quick: bool = False, root: Path | None = None) -> dict:
    """Run the experiments and write ``results.json``, ``results.md`` and ``preds/``."""
    root = Path.cwd() if root is None else Path(root)
    out = Path(out)
    if not out.is_absolute():
        out = root / out
    (out / "preds").mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    entries = _gcff(out, root)
    results = {"experiments": entries}
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    md = render_markdown(results)
    (out / "results.md").write_text(md)
    _log(f"wrote {out / 'results.json'} and results.md ({len(entries)} entries) in {time.time() - t0:.0f} s")
    print(md)
    return results
