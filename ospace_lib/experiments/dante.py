"""DANTE on Cocktail Party's five folds, under both fold protocols and on both files.

``reproduce`` trains :class:`~ospace_lib.baselines.dante.DanteDetector` (default
hyper-parameters, one seed) on every fold of

* both protocols: ours (``cv5``: validation is the block after the test block) and
  DANTE's (``cv5-dante``: validation sandwiches the test block; see
  :func:`~ospace_lib.experiments.splits.dante_folds`), each keeping the epoch with the best
  validation F1 at T=1 and tuning one cohesion threshold per T on validation frames;
* both Cocktail Party files: the GCFF ``.mat`` (``CocktailParty``, every other row of
  the report) and the DS_utils text file (``dsutils/CocktailParty``, the one DANTE's
  authors read; the same people and groups, orientations that differ for many people).

The test blocks are the same 64 frames under both protocols, so every row of the table
is scored on the same frames. GCFF (Cocktail Party's published setting) is run on the
DS_utils file too, and the put-forward pair model is trained under both protocols on
both files (:func:`~ospace_lib.experiments.beyond.dsutils_fold_runs` for the DS_utils
one), so that the comparison with DANTE is like for like: same file, frames and protocol.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from ..datasets import load_dataset
from ..predictions import write_predictions
from ..reference import DANTE_FOLDS, DANTE_MEAN
from .splits import part_frames, split_parts

__all__ = ["dante_runs", "dante_markdown", "FILES", "PROTOCOLS"]

#: The two Cocktail Party files: (dataset name, how the report calls it).
FILES = (("CocktailParty", "GCFF .mat"), ("dsutils/CocktailParty", "DS_utils"))
#: The two fold protocols: (split prefix, how the report calls it).
PROTOCOLS = (("cv5", "ours: validation the next block"), ("cv5-dante", "DANTE's: validation around the test block"))
#: How the report's table names each protocol.
PROTOCOL_SHORT = {"cv5": "ours", "cv5-dante": "DANTE's"}
#: Cocktail Party's published GCFF setting, used on the DS_utils file (which has none).
CP_GCFF = {"stride": 0.7, "mdl": 3.0}


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _slug(name: str) -> str:
    return name.replace("/", "-")


def _train_fold(name: str, protocol: str, k: int, seed: int, quick: bool, out: str) -> list:
    """Train DANTE on one fold of one file and write both T's prediction files; returns
    ``[(T, suffix, prediction file, threshold, best epoch)]``. A module-level function, so
    that a worker process can run it."""
    from ..baselines.dante import DanteDetector

    t = time.time()
    ds = load_dataset(name)
    split = f"{protocol}-fold{k}"
    p = split_parts(len(ds), split)
    det = DanteDetector(seed=seed, **({"max_epochs": 2} if quick else {}))
    det.fit(part_frames(ds, p["train"]), part_frames(ds, p["val"]))
    got = []
    for T, suffix in (("2/3", ""), ("1", "-T1")):
        pred = Path(out) / "preds" / f"dante{suffix}-{split}-{_slug(name)}.jsonl"
        write_predictions(pred, ds.frames, det.predict_frames(ds.frames, T=T))
        got.append((T, suffix, str(pred), det.thresholds_[T], det.history["best_epoch"]))
    _log(f"DANTE {name} {split}: {time.time() - t:.0f} s")
    return got


def dante_runs(out: Path, entry, quick: bool = False, seed: int = 0, workers: int | None = None) -> list:
    """Train and score DANTE on 2 files x 2 protocols x 5 folds; GCFF on the DS_utils file.

    ``entry`` makes a results.json entry from a written prediction file (see reproduce).
    ``quick`` trains two epochs a fold (for tests). The 20 trainings are independent and
    each computes on one torch thread, so they run side by side in ``workers`` processes
    (1 runs them here, one after another). Each fold is seeded on its own, so the
    prediction files and entries are the same either way. The workers are spawned, so
    they import the ``__main__`` module again; by default (None) they are used, one per
    CPU and at most 2, only where that is safe: under ``python -m`` (``make reproduce``)
    or in an interactive session, not from a script, which might lack the
    ``if __name__ == "__main__":`` guard (pass ``workers`` to choose)."""
    from ..baselines.gcff import GCFF

    jobs = [(name, protocol, k) for name, _ in FILES for protocol, _ in PROTOCOLS for k in range(1, 6)]
    if workers is None:
        main = sys.modules.get("__main__")
        safe = getattr(main, "__spec__", None) is not None or not hasattr(main, "__file__")
        workers = min(2, os.cpu_count() or 1) if safe else 1
    workers = max(1, int(workers))
    if workers == 1:
        done = [_train_fold(n, p, k, seed, quick, str(out)) for n, p, k in jobs]
    else:
        # spawned, not forked: the parent has run torch's thread pools already
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            done = list(pool.map(_train_fold, *zip(*[(n, p, k, seed, quick, str(out)) for n, p, k in jobs])))
    trained = dict(zip(jobs, done))
    entries = []
    for name, _ in FILES:
        ds = load_dataset(name)
        if name != "CocktailParty":  # the .mat file's GCFF entries come from reproduce's GCFF step
            pred = out / "preds" / f"gcff-{_slug(name)}.jsonl"
            write_predictions(pred, ds.frames, GCFF(**CP_GCFF).predict_frames(ds.frames))
            entries.append(entry("gcff", "gcff", name, "all", "all", slice(None), pred))
            for k in range(1, 6):
                sl = split_parts(len(ds), f"cv5-fold{k}")["test"]
                entries.append(entry("gcff", "gcff", name, f"cv5-fold{k}", "test", sl, pred))
        for protocol, _ in PROTOCOLS:
            for k in range(1, 6):
                split = f"{protocol}-fold{k}"
                test = split_parts(len(ds), split)["test"]
                for T, suffix, pred, threshold, epoch in trained[(name, protocol, k)]:
                    e = entry("dante" + suffix, "dante", name, split, "test", test, Path(pred))
                    # (no wall-clock seconds here: a rerun writes the same results.json)
                    e.update(tuned_for=f"T={T}", threshold=threshold, epoch=epoch)
                    entries.append(e)
    return entries


def _fold_means(r, name, prefix, dataset, one_output: bool = False):
    """Per-fold test F1 (T=2/3, T=1) of ``name`` under a protocol, or None if missing.

    ``one_output``: both T scored on the one detection tuned for T=1 (``NAME-T1``), as
    DANTE's authors score theirs; otherwise each T on the detection tuned for it."""
    splits = [f"{prefix}-fold{k}" for k in range(1, 6)]
    try:
        if one_output:
            return [tuple(r.find(name + "-T1", s, "test", dataset)[T]["f1"] for T in ("T=2/3", "T=1")) for s in splits]
        return [(r.f1(name, "2/3", s, "test", dataset), r.f1(name, "1", s, "test", dataset)) for s in splits]
    except KeyError:
        return None


def fold_rows(results, one_output: bool = False) -> list:
    """The rows of the five-fold comparison: (label, protocol, file, [(F1 2/3, F1 1)] * 5).

    The first row is DANTE's authors' saved results (quoted, not run here). Each of them
    is one detection per fold, the epoch kept by validation F1 at T=1, scored at both T
    (as their saved results files record it). ``one_output=True`` scores every learned row that way too:
    both T on the detection tuned for T=1; by default each T has its own cut."""
    from ..results import Results

    r = results if isinstance(results, Results) else Results(results["experiments"])
    rows = [("DANTE (its authors' saved results)", "DANTE's", "DS_utils", list(DANTE_FOLDS))]
    for name, label in (("dante", "DANTE (ours)"), ("beyond-affinity", "pair model (put forward)"),
                        ("beyond-affinity-no-scenes", "pair model, no synthetic scenes"),
                        ("paper-unweighted", "paper's model"), ("gcff", "GCFF")):
        for prefix, _ in PROTOCOLS:
            for ds, flabel in FILES:
                if name == "gcff" and prefix != "cv5":
                    continue  # GCFF learns nothing: one row per file
                v = _fold_means(r, name, prefix, ds, one_output and name != "gcff")  # GCFF has one already
                if v is not None:
                    rows.append((label, "—" if name == "gcff" else PROTOCOL_SHORT[prefix], flabel, v))
    return rows


def _cells(per_fold) -> str:
    """A table row's fold cells and its bold mean, F1 T=2/3 / T=1."""
    m = (sum(a for a, _ in per_fold) / 5, sum(b for _, b in per_fold) / 5)
    return " | ".join(f"{a:.3f} / {b:.3f}" for a, b in per_fold) + f" | **{m[0]:.3f} / {m[1]:.3f}**"


def dante_markdown(ex) -> list:
    """The report's section: every row of :func:`fold_rows`, fold by fold and the mean."""
    rows = fold_rows({"experiments": ex})
    if len(rows) < 2 or not any(lbl == "DANTE (ours)" for lbl, *_ in rows):
        return []
    lines = ["## DANTE and the five folds, both protocols, both files", "",
             "Every row is scored on the same five test blocks of 64 frames (F1 at T=2/3 / T=1; each T "
             "with its own cut tuned on validation frames). Protocols: ours, validation the block after "
             "the test block; DANTE's, validation the 32 frames on each side of it (64 on one side for "
             "the first and last fold), the epoch kept by validation F1 at T=1. Files: the GCFF `.mat` "
             "and the DS_utils text file DANTE's authors read (same groups, orientations differ for many "
             "people). The first row is quoted from the authors' saved results, not run here.", "",
             "| method | protocol | file | " + " | ".join(f"fold {k}" for k in range(1, 6)) + " | mean |",
             "|---|---|---|" + "---|" * 6]
    for label, protocol, file, v in rows:
        lines.append(f"| {label} | {protocol} | {file} | {_cells(v)} |")
    lines += ["", f"DANTE's authors' mean is {DANTE_MEAN[0]:.3f} / {DANTE_MEAN[1]:.3f}.", ""]
    lines += ["### One detection per fold, as DANTE's authors score", "",
              "DANTE's authors' saved results score one detection per fold (the epoch kept by "
              "validation F1 at T=1) at both T. Here every learned row is scored the same way: both T "
              "on its detection tuned for T=1 (its `-T1` prediction file), under DANTE's protocol. "
              "GCFF has one detection already.", "",
              "| method | file | " + " | ".join(f"fold {k}" for k in range(1, 6)) + " | mean |",
              "|---|---|" + "---|" * 6]
    for label, protocol, file, v in fold_rows({"experiments": ex}, one_output=True):
        if protocol != "ours":
            lines.append(f"| {label} | {file} | {_cells(v)} |")
    lines.append("")
    return lines
