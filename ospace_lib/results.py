"""Reading ``reports/results.json``: entries, a model's F1 at each T, the paper's claims.

``python -m ospace_lib reproduce`` writes one entry per scored part::

    {"name", "method", "dataset", "split", "part", "frames": [a, b], "pred_file",
     "T=2/3": {"precision", "recall", "f1"}, "T=1": {...}}

**The NAME / NAME-T1 convention.** A model's decoder is tuned on validation once for each
tolerance, and each tuning is its own experiment: the T=2/3 column of a model ``NAME``
comes from the entry ``NAME``, its T=1 column from ``NAME-T1``. GCFF (method ``gcff``)
tunes nothing, so one entry gives both columns. :meth:`Results.score` applies the rule,
so no lesson or report has to.

>>> r = load_results()                                           # doctest: +SKIP
>>> r.f1("paper-weighted", "T=1", part="test")                   # doctest: +SKIP
0.451...
>>> [c.holds for c in paper_claims(r)]                           # doctest: +SKIP

The lessons, ``reproduce``'s report (``reports/results.md``) and the tests all read the
file through this module.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .reference import PAPER_TEST_DROP, PAPER_VAL_F1

__all__ = ["TS", "PARTS", "RESULTS_PATH", "Results", "Claim", "load_results", "find", "fmt_prf",
           "paper_claims", "claims_markdown", "TOLERANCE", "FAR_LOWER"]

#: The two tolerances, as results.json keys them.
TS = ("T=2/3", "T=1")
#: The three parts of a split.
PARTS = ("train", "val", "test")
#: The committed report of a source checkout (``reports/results.json`` beside the package).
RESULTS_PATH = Path(__file__).resolve().parents[1] / "reports" / "results.json"

#: "near", "close", "rival", "slightly" in the paper's claims: at most this much F1 (about
#: two groups of a 32-frame part).
TOLERANCE = 0.05
#: "far lower": a relative drop of more than this.
FAR_LOWER = 0.15


def _t(T) -> str:
    """``"T=2/3"`` from ``"T=2/3"``, ``"2/3"``; ``"T=1"`` from ``"T=1"``, ``"1"``, ``1``."""
    s = str(T)
    s = s if s.startswith("T=") else f"T={s}"
    if s not in TS:
        raise ValueError(f"T must be one of {TS} (or '2/3', '1'), got {T!r}")
    return s


def find(ex, **kw):
    """The first entry of ``ex`` whose fields equal ``kw``, or None."""
    for e in ex:
        if all(e.get(k) == v for k, v in kw.items()):
            return e
    return None


def fmt_prf(s) -> str:
    """``"P / R / F1"`` of one score, three decimals."""
    return f"{s['precision']:.3f} / {s['recall']:.3f} / {s['f1']:.3f}"


class Results:
    """The entries of one results.json, with the lookups every lesson needs.

    Parameters
    ----------
    experiments : list of dict
        The file's ``"experiments"``.
    root : Path
        The folder the entries' ``pred_file`` paths are relative to (the repository root).
    """

    def __init__(self, experiments: list, root: Path | None = None):
        self.experiments = list(experiments)
        self.root = Path(root) if root is not None else RESULTS_PATH.parents[1]

    def __len__(self) -> int:
        return len(self.experiments)

    def __iter__(self):
        return iter(self.experiments)

    def names(self) -> list:
        """Every experiment name, sorted."""
        return sorted({e["name"] for e in self.experiments})

    def entries(self, **kw) -> list:
        """Every entry whose fields equal ``kw`` (e.g. ``name="gcff", split="all"``)."""
        return [e for e in self.experiments if all(e.get(k) == v for k, v in kw.items())]

    def find(self, name: str, split: str = "seq80", part: str = "test", dataset: str = "CocktailParty") -> dict:
        """The one entry of ``name`` on ``dataset``'s ``split`` / ``part``; KeyError naming
        what was asked when there is none or more than one."""
        hits = self.entries(name=name, dataset=dataset, split=split, part=part)
        if len(hits) != 1:
            raise KeyError(f"results.json has {len(hits)} entries named {name!r} for {dataset} {split} {part}, "
                           "expected exactly one")
        return hits[0]

    def has(self, name: str, **kw) -> bool:
        return bool(self.entries(name=name, **kw))

    def entry_for(self, name: str, T, split: str = "seq80", part: str = "test",
                  dataset: str = "CocktailParty") -> dict:
        """The entry that gives ``name``'s column at ``T``: ``NAME`` for T=2/3, ``NAME-T1``
        for T=1, except for GCFF entries (method ``gcff``), where one entry gives both."""
        T = _t(T)
        e = self.find(name, split, part, dataset)
        if T == "T=1" and e["method"] != "gcff":
            return self.find(name + "-T1", split, part, dataset)
        return e

    def score(self, name: str, T, split: str = "seq80", part: str = "test", dataset: str = "CocktailParty") -> dict:
        """``{"precision", "recall", "f1"}`` of ``name`` at ``T`` (the NAME / NAME-T1 rule)."""
        T = _t(T)
        return self.entry_for(name, T, split, part, dataset)[T]

    def f1(self, name: str, T, split: str = "seq80", part: str = "test", dataset: str = "CocktailParty") -> float:
        """F1 of ``name`` at ``T`` on one part (the NAME / NAME-T1 rule)."""
        return float(self.score(name, T, split, part, dataset)["f1"])

    def fold_f1(self, name: str, T, part: str = "test", dataset: str = "CocktailParty", k: int = 5) -> list:
        """F1 of ``name`` at ``T`` on each of the ``k`` sequential folds (``cv5-fold1`` ...)."""
        return [self.f1(name, T, f"cv5-fold{i}", part, dataset) for i in range(1, k + 1)]

    def pred_path(self, entry: dict) -> Path:
        """An entry's prediction file as a path that opens from anywhere."""
        p = Path(entry["pred_file"])
        return p if p.is_absolute() else self.root / p


def load_results(path: Path | str | None = None) -> Results:
    """Read a results.json (default: the checkout's ``reports/results.json``); the entries'
    prediction files are taken relative to the folder above ``reports/``."""
    path = RESULTS_PATH if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: python -m ospace_lib reproduce --out {path.parent} writes it "
                                "(`make reproduce` in a clone of the repository, which ships it)")
    data = json.loads(path.read_text())
    if "experiments" not in data:
        raise ValueError(f"{path}: no 'experiments' list; not a results.json written by reproduce")
    return Results(data["experiments"], root=path.resolve().parents[1])


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, checked: its words, the verdict and the numbers behind it."""

    text: str
    holds: bool
    evidence: str

    def line(self) -> str:
        return f"[{'holds' if self.holds else 'does not hold'}] {self.text}\n    {self.evidence}"


def paper_claims(results: Results | list) -> list[Claim]:
    """The seven claims of the paper's *Data Imbalance* and *Discussion* sections, each
    confirmed or refuted from the numbers (Cocktail Party, the sequential 80/10/10 split,
    and the five folds for the last one).

    "near", "close", "rival" and "slightly" mean within :data:`TOLERANCE` of F1; "far
    lower" a drop of more than :data:`FAR_LOWER`. The paper compared its model with GCFF's
    score over all 320 frames; each evidence line also gives GCFF on the same frames.
    Returns an empty list when the paper's experiments are not in the results.
    """
    r = results if isinstance(results, Results) else Results(results)
    if not (r.has("paper-unweighted", split="seq80") and r.has("paper-weighted", split="seq80")):
        return []
    f1 = r.f1
    g_all = {T: f1("gcff", T, "all", "all") for T in TS}
    claims = []

    def vs_gcff(name, part):
        return ("vs GCFF over all frames " + ", ".join(f"{f1(name, T, part=part) - g_all[T]:+.3f} at {T}" for T in TS)
                + "; vs GCFF on the same frames "
                + ", ".join(f"{f1(name, T, part=part) - f1('gcff', T, part=part):+.3f} at {T}" for T in TS))

    v = {T: f1("paper-unweighted", T, part="val") for T in TS}
    claims.append(Claim(
        f"1. The unweighted model reaches validation F1 {PAPER_VAL_F1['T=2/3']:.2f} at T=2/3 and "
        f"{PAPER_VAL_F1['T=1']:.2f} at T=1.",
        all(v[T] >= PAPER_VAL_F1[T] - TOLERANCE for T in TS),
        "ours " + ", ".join(f"{v[T]:.3f} at {T} (paper {PAPER_VAL_F1[T]:.3f})" for T in TS)))
    claims.append(Claim(
        "2. Its validation F1 beats the best published score at T=1 and is close to it at T=2/3.",
        v["T=1"] > g_all["T=1"] and v["T=2/3"] >= g_all["T=2/3"] - TOLERANCE,
        vs_gcff("paper-unweighted", "val")))
    claims.append(Claim(
        "3. Its training F1 outperforms all published models.",
        all(f1("paper-unweighted", T, part="train") > g_all[T] for T in TS),
        vs_gcff("paper-unweighted", "train")))
    drop = {T: 1 - f1("paper-unweighted", T, part="test") / v[T] for T in TS}
    claims.append(Claim(
        f"4. Test F1 is far lower than validation F1 (the paper: about {100 * PAPER_TEST_DROP:.0f} % lower).",
        all(d > FAR_LOWER for d in drop.values()),
        "drop from validation to test: " + ", ".join(f"{drop[T]:.3f} at {T}" for T in TS)))
    d = {(p, T): f1("paper-weighted", T, part=p) - f1("paper-unweighted", T, part=p) for p in PARTS for T in TS}
    claims.append(Claim(
        "5. Weighting multi-group frames lowers training and validation F1 slightly and raises test F1 slightly.",
        all(-TOLERANCE <= d[p, T] <= 0 for p in ("train", "val") for T in TS)
        and all(0 <= d["test", T] <= TOLERANCE for T in TS),
        "weighted - unweighted: " + "; ".join(f"{T}: " + ", ".join(f"{p} {d[p, T]:+.3f}" for p in PARTS) for T in TS)))
    claims.append(Claim(
        "6. Even weighted, the model's test F1 does not rival the best known model.",
        all(f1("paper-weighted", T) < f1("gcff", T) - TOLERANCE for T in TS),
        "weighted model - GCFF on the 32 test frames: "
        + ", ".join(f"{f1('paper-weighted', T) - f1('gcff', T):+.3f} at {T}" for T in TS)))
    g_val = {T: f1("gcff", T, part="val") for T in TS}
    g_test = {T: f1("gcff", T) for T in TS}
    folds = r.has("paper-unweighted", split="cv5-fold1") and r.has("gcff", split="cv5-fold1")
    if folds:
        mean = {(who, T): sum(r.fold_f1(who, T)) / 5 for who in ("paper-unweighted", "gcff") for T in TS}
        gap = {T: mean["paper-unweighted", T] - mean["gcff", T] for T in TS}
    claims.append(Claim(
        "7. The test frames are simply harder to predict: an unlucky split, not the model.",
        all(g_test[T] < g_val[T] for T in TS) and folds and all(gap[T] >= -TOLERANCE for T in TS),
        "GCFF test - validation: " + ", ".join(f"{g_test[T] - g_val[T]:+.3f} at {T}" for T in TS)
        + ("; five folds, mean model - GCFF: " + ", ".join(f"{gap[T]:+.3f} at {T}" for T in TS) if folds
           else "; the five folds are not in the results")))
    return claims


def claims_markdown(results: Results | list) -> list:
    """The report's section on the paper's claims (lines of markdown)."""
    claims = paper_claims(results)
    if not claims:
        return []
    out = ["### The paper's claims, checked", "",
           f"Each verdict is computed from results.json (the folds are tabled below): \"near\", \"close\", \"rival\" and \"slightly\" mean "
           f"within {TOLERANCE:.2f} of F1, \"far lower\" more than {100 * FAR_LOWER:.0f} % lower.", ""]
    for c in claims:
        out.append(f"- **{'holds' if c.holds else 'does not hold'}**: {c.text} ({c.evidence})")
    out += ["", f"{sum(c.holds for c in claims)} of {len(claims)} claims hold here.", ""]
    return out
