"""ospace_lib.results: the one reader of results.json (lookups, the NAME / NAME-T1 rule, the claims)."""

import json

import pytest

from ospace_lib.experiments.reproduce import render_markdown
from ospace_lib.results import (RESULTS_PATH, Claim, Results, claims_markdown, find, fmt_prf, load_results,
                                paper_claims)


def _score(f1, p=None, r=None):
    return {"precision": f1 if p is None else p, "recall": f1 if r is None else r, "f1": f1}


def _entry(name, split, part, f23, f1, method="model", dataset="CocktailParty"):
    return {"name": name, "method": method, "dataset": dataset, "split": split, "part": part, "frames": [0, 32],
            "pred_file": f"reports/preds/{name}.jsonl", "T=2/3": _score(f23), "T=1": _score(f1)}


def _toy():
    """A model's T=2/3-tuned entry holds a (wrong on purpose) T=1 column, so a reader that
    takes T=1 from NAME instead of NAME-T1 gets 0.111."""
    ex = [_entry("gcff", "all", "all", 0.85, 0.64, "gcff")]
    for part, (g23, g1) in {"train": (0.83, 0.61), "val": (0.90, 0.77), "test": (0.97, 0.78)}.items():
        ex.append(_entry("gcff", "seq80", part, g23, g1, "gcff"))
    vals = {"paper-unweighted": {"train": (0.82, 0.53), "val": (0.88, 0.69), "test": (0.37, 0.17)},
            "paper-weighted": {"train": (0.94, 0.67), "val": (0.90, 0.67), "test": (0.75, 0.45)}}
    for name, parts in vals.items():
        for part, (a, b) in parts.items():
            ex.append(_entry(name, "seq80", part, a, 0.111))
            ex.append(_entry(name + "-T1", "seq80", part, 0.222, b))
    for k in range(1, 6):
        ex.append(_entry("gcff", f"cv5-fold{k}", "test", 0.85, 0.64, "gcff"))
        ex.append(_entry("paper-unweighted", f"cv5-fold{k}", "test", 0.77, 0.111))
        ex.append(_entry("paper-unweighted-T1", f"cv5-fold{k}", "test", 0.222, 0.52))
    return Results(ex)


def test_find_and_the_name_t1_rule():
    r = _toy()
    assert r.find("paper-weighted", part="val")["T=2/3"]["f1"] == 0.90
    # T=2/3 from NAME, T=1 from NAME-T1 (never NAME's own T=1 column)
    assert r.f1("paper-weighted", "T=2/3", part="test") == 0.75
    assert r.f1("paper-weighted", "T=1", part="test") == 0.45
    assert r.f1("paper-weighted", "1", part="test") == 0.45            # "1" and "T=1" are the same
    # GCFF tunes nothing: one entry gives both columns
    assert r.f1("gcff", "T=1", part="val") == 0.77 and r.f1("gcff", "T=1", "all", "all") == 0.64
    assert r.fold_f1("paper-unweighted", "T=1") == [0.52] * 5
    assert r.score("paper-weighted", "T=1", part="test") == _score(0.45)
    with pytest.raises(ValueError, match="T must be"):
        r.f1("gcff", "T=1/2")


def test_find_names_what_is_missing_or_ambiguous():
    r = _toy()
    with pytest.raises(KeyError, match="0 entries named 'nothing'"):
        r.find("nothing")
    twice = Results(r.experiments + [r.find("gcff", part="test")])
    with pytest.raises(KeyError, match="2 entries"):
        twice.find("gcff", part="test")
    assert find(r.experiments, name="gcff", split="all")["part"] == "all"
    assert find(r.experiments, name="nothing") is None
    assert fmt_prf(_score(0.5, 0.25, 1.0)) == "0.250 / 1.000 / 0.500"


def test_claims_are_computed_not_written():
    claims = paper_claims(_toy())
    assert len(claims) == 7 and all(isinstance(c, Claim) for c in claims)
    # 1: validation 0.88 / 0.69 against the paper's 0.82 / 0.69 -> holds
    assert claims[0].holds and "0.880 at T=2/3" in claims[0].evidence
    # 4: test F1 0.37 against validation 0.88 -> far lower
    assert claims[3].holds
    # 5: weighting raises training F1 by 0.12: not "lowers slightly"
    assert not claims[4].holds
    # change the numbers and the verdict follows: an unweighted test F1 close to validation
    r = _toy()
    for e in r.experiments:
        if e["name"] in ("paper-unweighted", "paper-unweighted-T1") and e["split"] == "seq80" and e["part"] == "test":
            e["T=2/3"], e["T=1"] = _score(0.86), _score(0.68)
    assert not paper_claims(r)[3].holds
    assert paper_claims(Results([])) == []
    md = claims_markdown(_toy())
    assert md[0] == "### The paper's claims, checked" and sum(line.startswith("- **") for line in md) == 7


def test_load_results_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="make reproduce"):
        load_results(tmp_path / "results.json")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match="experiments"):
        load_results(tmp_path / "bad.json")
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "results.json").write_text(json.dumps({"experiments": _toy().experiments}))
    r = load_results(tmp_path / "reports" / "results.json")
    assert r.pred_path(r.find("gcff", "all", "all")) == tmp_path / "reports" / "preds" / "gcff.jsonl"


def test_the_committed_results_and_the_report_share_the_reader():
    r = load_results()
    assert RESULTS_PATH.is_file() and len(r) > 0
    assert "gcff" in r.names() and "paper-weighted-T1" in r.names()
    # the report's claims section is claims_markdown's, verbatim
    md = render_markdown({"experiments": r.experiments})
    assert "\n".join(claims_markdown(r)) in md
    assert r.pred_path(r.find("gcff", "all", "all")).is_file()
