"""A new room: det.adapt (labelled frames), det.calibrate (unlabelled ones), GCFF.tune and the CLI's --adapt-frames."""

import subprocess
import sys

import numpy as np
import pytest

import ospace_lib
from ospace_lib.baselines.gcff import GCFF, TUNE_MDLS, TUNE_STRIDES
from ospace_lib.beyond.adapt import (OnlineCalibration, cut_path, fit_calibration, frame_agreement, label_free_thresholds,
                                     linkage_path, sweep_cuts)
from ospace_lib.beyond.affinity import THRESHOLDS, AffinityDetector, average_link
from ospace_lib.checkpoint import CheckpointError, read_checkpoint, write_checkpoint
from ospace_lib.datasets import Frame
from ospace_lib.metrics import f1_at
from ospace_lib.reference import FIXED_GCFF


@pytest.fixture(scope="module")
def cp_only(cocktail):
    """A pair detector that has seen Cocktail Party only (a small one, for speed): Coffee
    Break is a new room for it."""
    return AffinityDetector(max_iter=60).fit(cocktail.frames[:256], cocktail.frames[256:288])


def _same(a, b):
    return a.thresholds_ == b.thresholds_ and a.calibration_ == b.calibration_ and a.T == b.T


def test_linkage_path_cuts_like_average_link(rng):
    for n in range(1, 10):
        for _ in range(20):
            p = np.round(rng.random(n * (n - 1) // 2), 1)  # rounded: ties exercise the tie rule
            path = linkage_path(n, p)
            for t in (0.05, 0.1, 0.35, 0.5, 0.9):
                assert np.array_equal(cut_path(n, path, t), average_link(n, p, t))


def test_adapt_returns_a_new_detector_and_leaves_the_original_unchanged(load_named):
    det = ospace_lib.pretrained()
    before = (dict(det.thresholds_), det.calibration_, det.T, repr(det.history))
    f = load_named("CoffeeBreak/Seq2").frames
    probe = f[30]
    p0 = det.predict(probe.xy, probe.yaw).extras["affinity"]
    new = det.adapt(f[:10])
    assert new is not det and isinstance(new, AffinityDetector)
    assert (dict(det.thresholds_), det.calibration_, det.T, repr(det.history)) == before
    assert np.array_equal(det.predict(probe.xy, probe.yaw).extras["affinity"], p0)
    assert new.history["adapted"]["frames"] == 10 and "adapted" not in det.history
    # the committed detector, loaded again, is the same as before
    assert ospace_lib.pretrained().thresholds_ == det.thresholds_
    # T selects the new detector's threshold only
    assert det.adapt(f[:10], T="1").T == "1" and det.T == "2/3"


def test_adapt_and_calibrate_are_deterministic(load_named):
    det = ospace_lib.pretrained()
    f = load_named("CoffeeBreak/Seq1").frames
    assert _same(det.adapt(f[:5]), det.adapt(list(f[:5])))
    assert _same(det.calibrate(f[:12]), det.calibrate(f[:12]))


def test_adapted_detector_saves_and_loads_with_its_calibration(load_named, tmp_path):
    det = ospace_lib.pretrained()
    f = load_named("CoffeeBreak/Seq2").frames
    new = det.adapt(f[:10])
    path = new.save(tmp_path / "room.npz")
    back = ospace_lib.load(path)
    assert _same(back, new)
    probe = f[40]
    assert np.allclose(back.predict(probe.xy, probe.yaw).extras["affinity"],
                       new.predict(probe.xy, probe.yaw).extras["affinity"])
    # a calibration that is not one is refused on the way in
    m, a = read_checkpoint(path)
    kind = m.pop("kind")
    for reserved in ("format", "format_version", "arrays"):
        m.pop(reserved, None)
    m["calibration"] = {"intercept": 0.0, "scale": 1.0, "gcff": [0.0]}
    bad = write_checkpoint(tmp_path / "bad.npz", kind, m, a)
    with pytest.raises(CheckpointError, match="calibration must be"):
        ospace_lib.load(bad)


def test_adapt_refuses_unlabelled_frames(load_named):
    det = ospace_lib.pretrained()
    f = load_named("CoffeeBreak/Seq2").frames[0]
    bare = Frame(timestamp=f.timestamp, ids=f.ids, xy=f.xy, yaw=f.yaw, groups=None)
    with pytest.raises(ValueError, match="no annotated groups"):
        det.adapt([bare])


def test_adapted_beats_zero_shot_on_a_held_out_room(load_named):
    # The protocol (reports/results.md, "A new room") finds the adapted detector above the
    # zero-shot one in Coffee Break Seq2's room at T=1 (and not at T=2/3, where it claims
    # nothing): the same here, live, for the detector the protocol trains without Coffee
    # Break (every other dataset and the synthetic scenes), adapted on the room's first 10
    # frames and scored on the frames after the first 20.
    from ospace_lib.experiments import beyond as B

    data = {n: load_named(n) for n in B.ALL_DATASETS}
    kept = [n for n in B.ALL_DATASETS if n not in B.LODO["CoffeeBreak"]]
    det = AffinityDetector(seed=0).fit(*B._pair_training(data, kept))
    ds = data["CoffeeBreak/Seq2"]
    later = ds.frames[20:]
    truth = [f.groups for f in later]
    new = det.adapt(ds.frames[:10])
    zero = f1_at(truth, det.predict_frames(later, T="1"), "1")
    adapted = f1_at(truth, new.predict_frames(later, T="1"), "1")
    assert adapted > zero + 0.01, (zero, adapted)


def test_the_label_free_rule_is_a_pure_function_of_unlabelled_frames(load_named):
    det = ospace_lib.pretrained()
    frames = load_named("CoffeeBreak/Seq1").frames[:15]
    bare = [Frame(timestamp=f.timestamp, ids=f.ids, xy=f.xy, yaw=f.yaw, groups=None) for f in frames]
    # wrong labels change nothing either
    wrong = [f.replace(groups=tuple((int(i),) for i in f.ids)) for f in frames]
    got = [det.calibrate(x).thresholds_ for x in (frames, bare, wrong)]
    assert got[0] == got[1] == got[2]
    assert det.calibrate(frames).thresholds_ == got[0]  # and again: deterministic
    assert all(t in THRESHOLDS for t in got[0].values())
    # the function itself reads positions, orientations, probabilities and features only
    feats = [det._features(f) for f in bare]
    probs = [det._probabilities(X) for X in feats]
    chosen, table = label_free_thresholds(bare, probs, feats, len(det.gcff_grid), THRESHOLDS,
                                          prefer=det.thresholds_)
    assert chosen == got[0] and set(table) == {float(t) for t in THRESHOLDS}
    for T in chosen:
        assert table[chosen[T]][T] == max(v[T] for v in table.values())


def test_pretrained_calibrates_on_a_room_s_frames_when_given_them(load_named):
    frames = load_named("CoffeeBreak/Seq1").frames[:12]
    a = ospace_lib.pretrained(calibrate_on=frames, T="1")
    b = ospace_lib.pretrained().calibrate(frames)
    assert a.thresholds_ == b.thresholds_ and a.T == "1"
    assert ospace_lib.pretrained().thresholds_ != a.thresholds_ or a.history.get("calibrated")
    with pytest.raises(ValueError, match="no cut to calibrate"):
        ospace_lib.pretrained("anyroom", calibrate_on=frames)


def test_calibrate_finds_the_room_s_cut_and_keeps_the_contract(cp_only, load_named):
    ds = load_named("CoffeeBreak/Seq2")
    cal = cp_only.calibrate(ds.frames)
    assert cal is not cp_only and cal.calibration_ is None
    f = ds.frames[5]
    d = cal.predict(f.xy, f.yaw)
    assert d.labels.shape == (f.n_people,) and d.extras["affinity"].shape == (f.n_people, f.n_people)
    assert cal.predict_frames(ds.frames[:3]) == [ospace_lib.Detection.id_groups(cal.predict(g.xy, g.yaw), g.ids)
                                                 for g in ds.frames[:3]]


def test_frame_agreement_is_match_frame_at_once(rng):
    from ospace_lib.groups import labels_to_groups
    from ospace_lib.metrics import match_frame

    for n in (1, 2, 3, 6, 11):
        ids = np.arange(100, 100 + n)
        parts = [rng.integers(0, k, n) for k in (1, 2, 3, n)] + [np.arange(n)]   # all alone too
        got = frame_agreement(parts, parts[::-1])
        for d, a in enumerate(parts):
            for r, b in enumerate(parts[::-1]):
                for t, T in enumerate(("2/3", "1")):
                    m = match_frame(labels_to_groups(ids, b), labels_to_groups(ids, a), T)
                    assert tuple(got[d, r, t]) == (m.precision, m.recall)


def test_the_online_rule_is_calibrate_on_the_frames_seen_so_far(cp_only, load_named):
    """Frame t's groups and cuts are those of det.calibrate(frames[:t + 1]): the rule that
    reads a whole room, run causally; the detector itself never changes."""
    frames = load_named("CoffeeBreak/Seq1").frames[:14]
    before = dict(cp_only.thresholds_)
    for T in ("2/3", "1"):
        online = OnlineCalibration(cp_only, T=T)
        moved = set()
        for t, f in enumerate(frames):
            got = online.update(f)
            ref = cp_only.calibrate(frames[:t + 1])
            assert online.thresholds_ == ref.thresholds_, t
            assert sorted(got) == sorted(ref.predict_frames([f], T=T)[0]), t
            moved.add(online.thresholds_[T])
        assert len(moved) > 1 or moved != {before[T]}   # the rule moved the cut in this new room
    assert cp_only.thresholds_ == before
    online.reset()
    assert online.thresholds_ == before and online.frames_seen == 0
    # a frame of one person is answered and not read
    one = Frame(timestamp="x", ids=[4], xy=[[0.0, 0.0]], yaw=[0.0])
    assert online.update(one) == [(4,)] and online.frames_seen == 0
    with pytest.raises(ValueError, match="pair detector"):
        OnlineCalibration(GCFF(**FIXED_GCFF))
    with pytest.raises(ValueError):
        OnlineCalibration(cp_only, T="3/4")
    # without a T of its own it follows the detector's, as a plain tracker does
    import copy

    det = copy.deepcopy(cp_only)
    follows = OnlineCalibration(det)
    assert follows.T == "2/3"
    det.T = "1"
    assert follows.T == "1" and OnlineCalibration(det, T="2/3").T == "2/3"
    follows.T = "2/3"                 # a T of its own, then the detector's again
    assert follows.T == "2/3" and det.T == "1"
    follows.T = None
    assert follows.T == "1"


def test_sweep_cuts_matches_predict_frames(cp_only, load_named):
    frames = load_named("CoffeeBreak/Seq1").frames[:8]
    probs = cp_only.frame_probabilities(frames)
    cuts = sweep_cuts(frames, probs, (0.3, cp_only.thresholds_["2/3"]))
    assert cuts[cp_only.thresholds_["2/3"]] == cp_only.predict_frames(frames, probabilities=probs)


def test_fit_calibration_is_the_identity_without_evidence_and_moves_with_it(rng):
    p = rng.random(200)
    G = (rng.random((200, 3)) > 0.5).astype(float)
    y = (rng.random(200) < p).astype(float)   # calibrated already: little to change
    cal = fit_calibration(p, G, y, ridge=30.0)
    assert abs(cal["scale"] - 1) < 0.3 and abs(cal["intercept"]) < 0.3
    y_shift = (rng.random(200) < np.clip(p + 0.4, 0, 1)).astype(float)  # the room says "more together"
    assert fit_calibration(p, G, y_shift, ridge=30.0)["intercept"] > cal["intercept"] + 0.3
    huge = fit_calibration(p, G, y_shift, ridge=1e9)
    assert abs(huge["scale"] - 1) < 1e-6 and abs(huge["intercept"]) < 1e-6


def _pair_frames():
    """Two obvious pairs far apart: every setting of the grid finds them."""
    out = []
    for t in range(3):
        xy = np.array([[0.0, 0.0], [1.0, 0.0], [20.0, 0.0], [21.0, 0.0]]) + 0.01 * t
        yaw = np.array([0.0, np.pi, 0.0, np.pi])
        out.append(Frame(timestamp=t, ids=[1, 2, 3, 4], xy=xy, yaw=yaw, groups=((1, 2), (3, 4))))
    return out


def test_gcff_tune_picks_the_best_setting_and_breaks_ties_towards_its_own(cocktail):
    frames = _pair_frames()
    start = GCFF(**FIXED_GCFF)
    g = start.tune(frames)
    assert (g.stride, g.mdl) == (0.7, 3.0) and g is not start and (start.stride, start.mdl) == (0.7, 3.0)
    assert len(g.tuning_) == len(TUNE_STRIDES) * len(TUNE_MDLS)
    best = max(g.tuning_.values())
    ties = [k for k, v in g.tuning_.items() if v == best]
    assert len(ties) > 1  # a real tie: the rule decided
    # from another start, the tie goes to the grid setting nearest it
    assert (lambda h: (h.stride, h.mdl))(GCFF(stride=0.42, mdl=1.1).tune(frames)) == (0.4, 1.0)
    # on real frames: the chosen setting is the grid's best, and its F1 is the real F1
    real = cocktail.frames[:10]
    for T in ("2/3", "1"):
        h = start.tune(real, T=T)
        assert h.T == T and start.T == "2/3"          # says what it was tuned for, as adapt does
        assert h.tuning_[(h.stride, h.mdl)] == max(h.tuning_.values())
        assert h.tuning_[(h.stride, h.mdl)] == pytest.approx(f1_at([f.groups for f in real], h.predict_frames(real), T))
        some = (0.3, 6.0)
        assert h.tuning_[some] == pytest.approx(f1_at([f.groups for f in real],
                                                      GCFF(*some).predict_frames(real), T))
    with pytest.raises(ValueError, match="no frames"):
        start.tune([])


def test_cli_adapt_frames(tmp_path, load_named, capsys):
    import json

    from ospace_lib.cli import main

    ds = load_named("CoffeeBreak/Seq2")
    out = tmp_path / "p.jsonl"
    assert main(["predict", "--method", "model", "--model", "affinity", "--data", "CoffeeBreak/Seq2",
                 "--adapt-frames", "0:10", "--out", str(out)]) == 0
    want = ospace_lib.pretrained().adapt(ds.frames[0:10]).predict_frames(ds)
    got = [json.loads(line)["groups"] for line in out.read_text().splitlines()]
    assert [sorted(map(sorted, g)) for g in got] == [sorted(map(sorted, g)) for g in want]
    capsys.readouterr()
    assert main(["predict", "--method", "gcff", "--data", "CoffeeBreak/Seq2", "--adapt-frames", "0:10",
                 "--out", str(tmp_path / "g.jsonl")]) == 0
    assert "stride 0.5 m, mdl 3.0" in capsys.readouterr().err
    for bad, says in (("ten", "A:B"), ("5:5", "selects no frame"), ("0:10:2", "A:B"), ("900:999", "reaches past the")):
        assert main(["predict", "--method", "gcff", "--data", "CoffeeBreak/Seq2", "--adapt-frames", bad,
                     "--out", str(tmp_path / "x.jsonl")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err and err.startswith("error: "), (bad, err)
    assert main(["predict", "--method", "model", "--model", "anyroom", "--data", "CoffeeBreak/Seq2",
                 "--adapt-frames", "0:10", "--out", str(tmp_path / "y.jsonl")]) == 2
    err = capsys.readouterr().err
    assert "only the pair detector" in err and err.count("\n") == 1
    # and as a program: status 2, one line, no traceback
    p = subprocess.run([sys.executable, "-m", "ospace_lib", "predict", "--method", "model", "--model", "affinity",
                        "--data", "CoffeeBreak/Seq2", "--adapt-frames", "10:5", "--out", str(tmp_path / "z.jsonl")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
