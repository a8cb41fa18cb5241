"""The README's result tables say what ``reports/results.json`` holds.

The README is written by hand; each row checked here is rebuilt from the committed
results (the same reader the lessons use) and must appear in it verbatim, so a report
that changes without its README, or a number mistyped, fails here.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from ospace_lib.reference import DANTE_MEAN, FOLD_TARGET, PUBLISHED_GCFF
from ospace_lib.results import load_results

ROOT = Path(__file__).resolve().parents[1]
#: the README with its line breaks and runs of spaces as single spaces (rewrapping changes nothing)
README = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
R = load_results(ROOT / "reports" / "results.json")


def pair(a: float, b: float) -> str:
    return f"{a:.3f} / {b:.3f}"


def part(name, split="seq80", part="test", dataset="CocktailParty") -> str:
    return pair(R.f1(name, "T=2/3", split, part, dataset), R.f1(name, "T=1", split, part, dataset))


def folds(name, protocol="cv5", dataset="CocktailParty") -> str:
    """The mean over the five test blocks of ``protocol`` (``cv5`` or ``cv5-dante``)."""
    return pair(*(np.mean([R.f1(name, T, f"{protocol}-fold{k}", "test", dataset) for k in range(1, 6)])
                  for T in ("T=2/3", "T=1")))


def gcff_row(label, dataset):
    pub = PUBLISHED_GCFF[dataset]
    return (f"| {label} | {R.f1('gcff', 'T=2/3', 'all', 'all', dataset):.3f} ({pub['T=2/3'][2]:.3f}) "
            f"| {R.f1('gcff', 'T=1', 'all', 'all', dataset):.3f} ({pub['T=1'][2]:.3f}) |")


def lodo(name) -> str:
    """The mean over the four datasets, each left out of training, every frame scored."""
    rooms = ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA")
    return pair(*(np.mean([R.f1(name, T, "lodo", "all", d) for d in rooms]) for T in ("T=2/3", "T=1")))


DS = "dsutils/CocktailParty"
ROWS = {
    "GCFF, Cocktail Party": gcff_row("Cocktail Party", "CocktailParty"),
    "GCFF, Coffee Break Seq1": gcff_row("Coffee Break Seq1", "CoffeeBreak/Seq1"),
    "GCFF, Coffee Break Seq2": gcff_row("Coffee Break Seq2", "CoffeeBreak/Seq2"),
    "paper, unweighted": f"| `paper-unweighted` (ours) | {part('paper-unweighted', part='val')} "
                         f"| {part('paper-unweighted')} |",
    "paper, weighted": f"| `paper-weighted` (ours) | {part('paper-weighted', part='val')} | {part('paper-weighted')} |",
    "paper, GCFF": f"| GCFF on the same frames | {part('gcff', part='val')} | {part('gcff')} |",
    "pair model, test frames": f"| the paper's test frames | {part('beyond-affinity')} | — | {part('gcff')} |",
    "pair model, our folds": f"| 5 sequential folds, mean (our protocol) | {folds('beyond-affinity')} "
                             f"| {folds('beyond-affinity-no-scenes')} | {folds('gcff')} |",
    # GCFF tunes nothing: DANTE's folds have the same test blocks as ours
    "pair model, DANTE's folds": f"| 5 sequential folds, mean (DANTE's protocol) "
                                 f"| {folds('beyond-affinity', 'cv5-dante')} "
                                 f"| {folds('beyond-affinity-no-scenes', 'cv5-dante')} | {folds('gcff')} |",
    "DANTE, DS_utils": f"| DANTE (ours), DS_utils file | {folds('dante', 'cv5-dante', DS)} "
                       f"| {folds('dante', 'cv5', DS)} |",
    "DANTE, .mat": f"| DANTE (ours), GCFF `.mat` file | {folds('dante', 'cv5-dante')} | {folds('dante')} |",
    "pair model, DS_utils": f"| `beyond-affinity` (put forward), DS_utils file "
                            f"| {folds('beyond-affinity', 'cv5-dante', DS)} | {folds('beyond-affinity', 'cv5', DS)} |",
    "pair model, .mat": f"| `beyond-affinity` (put forward), GCFF `.mat` file "
                        f"| {folds('beyond-affinity', 'cv5-dante')} | {folds('beyond-affinity')} |",
    "a new room": f"| mean of the four | {lodo('beyond-newroom-zeroshot')} | {lodo('beyond-newroom-unlabelled')} "
                  f"| {lodo('gcff-newroom-fixed')} |",
}


def robustness() -> dict:
    """results.json's robustness section: ``{(position, orientation_deg, drop): {detector: {T: F1}}}``."""
    rob = json.loads((ROOT / "reports" / "results.json").read_text())["robustness"]
    return {(c["position"], c["orientation_deg"], c["drop"]): c["f1"] for c in rob["conditions"]}


def missing(readme: str) -> list:
    """The names of the rows of :data:`ROWS` that ``readme`` (whitespace collapsed) lacks."""
    return [what for what, row in ROWS.items() if row not in readme]


@pytest.mark.parametrize("what", list(ROWS))
def test_readme_row_is_the_report(what):
    row = ROWS[what]
    assert row in README, f"README lacks the row the report gives for {what}: {row}"


def test_a_changed_number_is_caught():
    """One digit of one README row changed (the last of its first number, as a typo or a
    report rerun without its README would) makes exactly that row missing."""
    assert missing(README) == []
    row = ROWS["paper, weighted"]
    cell = row.split("|")[2].strip()                     # "0.897 / 0.669"
    typo = cell[:4] + str((int(cell[4]) + 1) % 10) + cell[5:]
    edited = README.replace(row, row.replace(cell, typo, 1))
    assert edited != README
    assert missing(edited) == ["paper, weighted"]


def test_readme_new_room_misses_and_robustness_are_the_report():
    """The sentences that give the k = 10 target's two misses and the robustness target."""
    f = {(n, d, T): R.f1(n, T, "newroom", "test", d) for n in ("beyond-newroom-k10", "gcff-newroom-k10")
         for d in ("CoffeeBreak/Seq1", "CoffeeBreak/Seq2") for T in ("T=2/3", "T=1")}
    seq1 = f"Seq1 at T=2/3 ({f['beyond-newroom-k10', 'CoffeeBreak/Seq1', 'T=2/3']:.3f} against " \
           f"{f['gcff-newroom-k10', 'CoffeeBreak/Seq1', 'T=2/3']:.3f})"
    seq2 = f"Seq2 at T=1 ({f['beyond-newroom-k10', 'CoffeeBreak/Seq2', 'T=1']:.3f} against " \
           f"{f['gcff-newroom-k10', 'CoffeeBreak/Seq2', 'T=1']:.3f})"
    assert seq1 in README and seq2 in README
    cond = robustness()
    clean, noisy = cond[0.0, 0, 0.0], cond[0.2, 30, 0.0]
    pf, g = "pair detector (put forward)", "GCFF"
    said = (f"it falls from {clean[pf]['T=2/3']:.3f} to {noisy[pf]['T=2/3']:.3f} at T=2/3, "
            f"GCFF from {clean[g]['T=2/3']:.3f} to {noisy[g]['T=2/3']:.3f}")
    assert said in README


def one_detection(name, protocol="cv5-dante", dataset=DS) -> str:
    """Both T scored on the detection tuned for T=1 (``NAME-T1``), mean of the five test blocks."""
    return pair(*(np.mean([R.find(name + "-T1", f"{protocol}-fold{k}", "test", dataset)[T]["f1"] for k in range(1, 6)])
                  for T in ("T=2/3", "T=1")))


def k10_cells() -> int:
    """In how many (dataset, T) cells the detector adapted on 10 frames is at least GCFF tuned on them."""
    rooms = ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA")
    return sum(R.f1("beyond-newroom-k10", T, "newroom", "test", d) >= R.f1("gcff-newroom-k10", T, "newroom", "test", d)
               for d in rooms for T in ("T=2/3", "T=1"))


def robustness_losses() -> dict:
    """F1 lost at T=2/3 from clean to 0.2 m and 30° of noise, by detector."""
    cond = robustness()
    return {n: cond[0.0, 0, 0.0][n]["T=2/3"] - cond[0.2, 30, 0.0][n]["T=2/3"]
            for n in ("pair detector (put forward)", "GCFF")}


def glance_rows() -> dict:
    """The README's "targets at a glance" table, rebuilt (the status column too)."""
    authors = pair(*DANTE_MEAN)
    test = part("beyond-affinity")
    lodo_gcff = lodo("gcff-newroom-fixed")
    loss = robustness_losses()
    cells = k10_cells()
    nums = lambda s: [float(x) for x in s.split(" / ")]  # noqa: E731
    folds_met = any(all(a >= t for a, t in zip(nums(x), (FOLD_TARGET["T=2/3"], FOLD_TARGET["T=1"])))
                    for x in (one_detection("beyond-affinity"), folds("beyond-affinity", "cv5-dante", DS)))
    dante_met = all(abs(a - t) <= 0.03 for a, t in zip(nums(folds("dante", "cv5-dante", DS)), DANTE_MEAN))
    dante_their_way = all(abs(a - t) <= 0.03 for a, t in zip(nums(one_detection("dante")), DANTE_MEAN))
    return {
        "test frames": f"| the pair detector on the paper's test frames: at least GCFF ({part('gcff')}) | {test} | "
                       + ("met |" if R.f1("beyond-affinity", "T=2/3") >= R.f1("gcff", "T=2/3")
                          and R.f1("beyond-affinity", "T=1") >= R.f1("gcff", "T=1") else "**not met** |"),
        "five folds": f"| five folds, mean: at least {FOLD_TARGET['T=2/3']:.2f} / {FOLD_TARGET['T=1']:.2f}, above "
                      f"DANTE's authors' {authors} (their protocol and file) | {one_detection('beyond-affinity')} "
                      f"with one detection per fold, as they score (a cut per T: "
                      f"{folds('beyond-affinity', 'cv5-dante', DS)}; our protocol on the `.mat` file: "
                      f"{folds('beyond-affinity')}) | " + ("met |" if folds_met else "**not met** |"),
        "DANTE": f"| our DANTE within 0.03 of its authors' {authors} (their protocol and file) "
                 f"| {folds('dante', 'cv5-dante', DS)} with a cut per T (one detection per fold, as they score: "
                 f"{one_detection('dante')}, {DANTE_MEAN[0] - nums(one_detection('dante'))[0]:.3f} below at T=2/3) | "
                 + (("met with a cut per T; just outside scored their way |" if not dante_their_way
                     else "met, with a cut per T and scored their way |") if dante_met else "**not met** |"),
        "new room": f"| a new room, zero-shot, mean of the four datasets left out: at least GCFF with one fixed "
                    f"setting ({lodo_gcff}) | {lodo('beyond-newroom-zeroshot')} | "
                    + ("met |" if all(a >= b for a, b in zip(nums(lodo("beyond-newroom-zeroshot")), nums(lodo_gcff)))
                       else "**not met** |"),
        "k = 10": f"| adapted on 10 labelled frames: at least GCFF tuned on the same frames, in all 8 (dataset, T) "
                  f"cells | {cells} of 8 cells | " + ("met |" if cells == 8 else "**not met** |"),
        "robustness": f"| a tracker's noise of 0.2 m and 30°: lose at most 0.05 at T=2/3, and less than GCFF (which "
                      f"loses {loss['GCFF']:.3f}) | loses {loss['pair detector (put forward)']:.3f} | "
                      + ("met |" if loss["pair detector (put forward)"] <= 0.05
                         and loss["pair detector (put forward)"] < loss["GCFF"] else "**not met** |"),
    }


@pytest.mark.parametrize("what", list(glance_rows()))
def test_readme_targets_at_a_glance_are_the_report(what):
    row = glance_rows()[what]
    assert row in README, f"README's targets at a glance lacks the row the report gives for {what}: {row}"
