"""The new-room protocol (ospace_lib.experiments.newroom): its entries, frames, baselines, report and figure."""

import json

import pytest

from ospace_lib.baselines.gcff import GCFF
from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
from ospace_lib.experiments.newroom import FIRST, KS, newroom_figure, newroom_markdown, newroom_runs
from ospace_lib.experiments.reproduce import _Entries
from ospace_lib.predictions import score_prediction_file
from ospace_lib.reference import FIXED_GCFF
from ospace_lib.results import find


@pytest.fixture(scope="module")
def protocol(cocktail, load_named, tmp_path_factory):
    """The protocol on one room (Coffee Break Seq2) for a small detector that never saw it."""
    root = tmp_path_factory.mktemp("newroom")
    (root / "reports" / "preds").mkdir(parents=True)
    det = AffinityDetector(max_iter=40).fit(cocktail.frames[:256], cocktail.frames[256:288])
    ds = load_named("CoffeeBreak/Seq2")
    cache = FeatureCache()
    entries = newroom_runs(root / "reports", _Entries(root), {ds.name: det}, {ds.name: ds}, cache)
    return root, det, ds, entries


def test_every_method_is_scored_on_the_same_frames(protocol):
    root, det, ds, entries = protocol
    test = [e for e in entries if e["split"] == "newroom"]
    assert {tuple(e["frames"]) for e in test} == {(FIRST, len(ds))}
    names = {e["name"] for e in test}
    want = {"beyond-newroom-zeroshot", "beyond-newroom-unlabelled", "gcff-newroom-fixed", "gcff-newroom-published"}
    want |= {f"beyond-newroom-k{k}" for k in KS} | {f"gcff-newroom-k{k}" for k in KS}
    want |= {n + "-T1" for n in want if n.startswith("beyond") or n.startswith("gcff-newroom-k")}
    assert names == want
    every = [e for e in entries if e["split"] == "lodo"]
    assert {tuple(e["frames"]) for e in every} == {(0, len(ds))}
    assert all(e["part"] in ("test", "all") for e in entries)


def test_entries_rescore_from_their_prediction_files(protocol):
    root, det, ds, entries = protocol
    for e in entries:
        res = score_prediction_file(ds, root / e["pred_file"], slice(*e["frames"]))
        assert res["T=2/3"] == e["T=2/3"] and res["T=1"] == e["T=1"], e["name"]
        lines = (root / e["pred_file"]).read_text().splitlines()
        assert [json.loads(line)["timestamp"] for line in lines] == [f.timestamp for f in ds.frames]


def test_baselines_are_the_settings_they_say(protocol):
    root, det, ds, entries = protocol
    fixed = find(entries, name="gcff-newroom-fixed", split="newroom")
    assert fixed["params"] == FIXED_GCFF
    pub = find(entries, name="gcff-newroom-published")
    assert pub["params"] == {"stride": ds.stride, "mdl": ds.mdl}
    for k in KS:
        for name, T in ((f"gcff-newroom-k{k}", "2/3"), (f"gcff-newroom-k{k}-T1", "1")):
            e = find(entries, name=name)
            g = GCFF(**FIXED_GCFF).tune(ds.frames[:k], T=T)
            assert e["params"] == {"stride": g.stride, "mdl": g.mdl} and e["tuned_on"] == [0, k]
    # the adapted detectors saw their first k frames only, and adapting is the library's det.adapt
    for k in KS:
        e = find(entries, name=f"beyond-newroom-k{k}")
        assert e["adapted_on"] == [0, k]
        assert e["threshold"] == det.adapt(ds.frames[:k]).thresholds_["2/3"]
    z = find(entries, name="beyond-newroom-zeroshot", split="newroom")
    assert z["threshold"] == det.thresholds_["2/3"]


def test_report_and_figure_come_from_the_entries(protocol, tmp_path):
    root, det, ds, entries = protocol
    md = "\n".join(newroom_markdown(entries, find))
    assert "| CoffeeBreak/Seq2 |" in md and "Target: adapted on 10 frames" in md
    k10 = find(entries, name="beyond-newroom-k10")
    assert f"{k10['T=2/3']['f1']:.3f}" in md
    path = newroom_figure({"experiments": entries}, tmp_path / "newroom.png")
    assert path.is_file() and path.stat().st_size > 10_000
    assert newroom_markdown([], find) == [] and newroom_figure({"experiments": []}, tmp_path / "x.png") is None


def test_the_committed_report_has_the_protocol():
    # the committed reports/results.json carries every dataset's protocol entries
    from pathlib import Path

    results = json.loads((Path(__file__).resolve().parents[1] / "reports" / "results.json").read_text())
    ex = results["experiments"]
    for d in ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"):
        for k in KS:
            assert find(ex, name=f"beyond-newroom-k{k}", dataset=d, split="newroom")
            assert find(ex, name=f"gcff-newroom-k{k}-T1", dataset=d, split="newroom")
    assert (Path(__file__).resolve().parents[1] / "reports" / "figures" / "newroom.png").is_file()
