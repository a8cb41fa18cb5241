"""The committed report: every number in results.json re-scores from its prediction file."""

import json
from pathlib import Path

import pytest

from ospace_lib.predictions import score_prediction_file
from ospace_lib.experiments.reproduce import render_markdown

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "reports" / "results.json"


@pytest.fixture(scope="module")
def results():
    # committed with the code: a missing file is a failure, not a reason to skip
    assert RESULTS.is_file(), f"{RESULTS} is missing: it is committed; `make reproduce` rebuilds it"
    return json.loads(RESULTS.read_text())


def test_every_entry_rescores_exactly(results, load_named):
    # the one test here that needs the datasets (skipped without them, a failure under CI)
    assert results["experiments"]
    for e in results["experiments"]:
        ds = load_named(e["dataset"])
        res = score_prediction_file(ds, ROOT / e["pred_file"], slice(*e["frames"]))
        for T in ("T=2/3", "T=1"):
            for k in ("precision", "recall", "f1"):
                assert res[T][k] == pytest.approx(e[T][k], abs=1e-12), (e["name"], e["split"], e["part"], T, k)


def test_markdown_is_made_from_the_json(results):
    md = (ROOT / "reports" / "results.md").read_text()
    assert md == render_markdown(results)


def test_schema(results):
    for e in results["experiments"]:
        assert set(e) >= {"name", "method", "dataset", "split", "part", "frames", "pred_file", "T=2/3", "T=1"}
        assert e["method"] in ("gcff", "model", "dante") and e["part"] in ("all", "train", "val", "test")
        assert not Path(e["pred_file"]).is_absolute()
    names = {e["name"] for e in results["experiments"]}
    assert "gcff" in names


def test_every_prediction_file_belongs_to_an_entry(results):
    used = {(ROOT / e["pred_file"]).resolve() for e in results["experiments"]}
    stale = [p.name for p in (ROOT / "reports" / "preds").glob("*.jsonl") if p.resolve() not in used]
    assert not stale, f"prediction files no experiment writes: {stale}"


def test_the_put_forward_model_has_every_required_part(results):
    from ospace_lib.experiments.beyond import PUT_FORWARD

    ex = results["experiments"]
    have = {(e["name"], e["split"], e["part"]) for e in ex if e["dataset"] == "CocktailParty"}
    for name in (PUT_FORWARD, PUT_FORWARD + "-T1"):
        assert (name, "seq80", "test") in have
        assert all((name, f"cv5-fold{k}", "test") in have for k in range(1, 6))
    for n in ("CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"):
        assert any(e["name"] == PUT_FORWARD and e["dataset"] == n and e["part"] == "test" for e in ex)
        assert any(e["name"] == "beyond-lodo" and e["dataset"] == n for e in ex)


def test_reproduce_rebuilds_the_detectors_in_a_clone_and_never_into_an_installed_package(monkeypatch, tmp_path):
    from types import SimpleNamespace

    import ospace_lib.registry as registry
    from ospace_lib.experiments.beyond import rebuilt_detector_path

    here = Path(registry.WEIGHTS["affinity"].path)
    assert (here.parents[2] / "pyproject.toml").is_file()          # this test runs in a clone
    assert rebuilt_detector_path("affinity", tmp_path / "reports") == here
    installed = tmp_path / "site-packages" / "ospace_lib" / "pretrained" / "affinity.npz"
    monkeypatch.setitem(registry.WEIGHTS, "affinity", SimpleNamespace(path=installed))
    assert rebuilt_detector_path("affinity", tmp_path / "reports") == tmp_path / "reports" / "pretrained" / "affinity.npz"
