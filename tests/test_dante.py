"""DANTE (ospace_lib.baselines.dante) on real data: its coordinates, dominant sets, a short
training run, checkpoints (round trip and hostile files), bad input, and DANTE's folds.

The detectors here are small and trained for a few epochs: the file stays well under 30 s.
"""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

import ospace_lib
from ospace_lib.baselines import dante as D
from ospace_lib.baselines.dante import DanteDetector, dominant_sets, groups_from_sets, mirror, pair_features
from ospace_lib.checkpoint import CheckpointError, read_checkpoint, write_checkpoint
from ospace_lib.datasets import Frame, seq_split
from ospace_lib.experiments.splits import dante_folds, part_frames, split_parts
from ospace_lib.metrics import score_both

SMALL = dict(dyad_filters=(16,), context_filters=(32,), dense_units=(64,))


def _turn(xy, yaw, a, shift=(0.0, 0.0)):
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return xy @ R.T + shift, yaw + a


@pytest.fixture(scope="module")
def parts(cocktail):
    s = seq_split(len(cocktail))
    return cocktail.frames[s["train"]][::3], cocktail.frames[s["val"]]


@pytest.fixture(scope="module")
def trained(parts):
    train, val = parts
    return DanteDetector(**SMALL, max_epochs=6, seed=0).fit(train, val)


# ------------------------------------------------------------------ pair-centred coordinates
def test_pair_centred_coordinates_of_two_people_facing_each_other():
    dyad, ctx, i, j = pair_features([[0.0, 0.0], [2.0, 0.0]], [0.0, np.pi])
    assert (i.tolist(), j.tolist()) == ([0, 1], [1, 0]) and ctx.shape == (2, 0, 4)
    # pair (0, 1): the x axis runs from person 1 to person 0, so 0 sits at x = +1 facing -x
    np.testing.assert_allclose(dyad[0], [[1, 0, -1, 0], [-1, 0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(dyad[1], dyad[0], atol=1e-12)       # the same scene seen from (1, 0)


def test_pair_features_ignore_moving_and_turning_the_floor(cocktail, load_named):
    frames = list(cocktail.frames[::40]) + list(load_named("dsutils/CocktailParty").frames[::80])
    for f in frames:
        base = pair_features(f.xy, f.yaw)
        for a, shift in ((0.9, (31.0, -12.5)), (-2.7, (0.0, 0.0)), (np.pi, (-4.0, 100.0))):
            xy, yaw = _turn(f.xy, f.yaw, a, shift)
            moved = pair_features(xy, yaw)
            for b, m in zip(base, moved):
                np.testing.assert_allclose(m, b, atol=1e-9)
        # a flip of the room is the mirror across each pair's axis, as fit's augmentation assumes
        flipped = pair_features(f.xy * [-1, 1] + [5.0, 0.0], np.pi - f.yaw)
        np.testing.assert_allclose(flipped[0], mirror(base[0]), atol=1e-9)
        np.testing.assert_allclose(flipped[1], mirror(base[1]), atol=1e-9)


def test_context_holds_everyone_else_in_order(cocktail):
    f = cocktail.frames[10]
    P = f.n_people
    dyad, ctx, i, j = pair_features(f.xy, f.yaw)
    assert dyad.shape == (P * (P - 1), 2, 4) and ctx.shape == (P * (P - 1), P - 2, 4)
    for r in range(len(i)):
        # written out: turn the floor by -phi about the midpoint, phi the direction from j to i
        phi = np.arctan2(*(f.xy[i[r]] - f.xy[j[r]])[::-1])
        xy, yaw = _turn(f.xy - (f.xy[i[r]] + f.xy[j[r]]) / 2, f.yaw, -phi)
        want = np.c_[xy, np.cos(yaw), np.sin(yaw)]
        others = [k for k in range(P) if k not in (i[r], j[r])]
        np.testing.assert_allclose(dyad[r], want[[i[r], j[r]]], atol=1e-9)
        np.testing.assert_allclose(ctx[r], want[others], atol=1e-9)


# ------------------------------------------------------------------------- dominant sets
def test_dominant_sets_of_a_hand_made_matrix():
    A = np.full((6, 6), 0.05)
    A[np.ix_([0, 2, 4], [0, 2, 4])] = 0.9
    A[1, 3] = A[3, 1] = 0.8
    A[0, 5] = A[5, 0] = 0.3          # 5 likes 0 a little: not enough to join
    np.fill_diagonal(A, 0.0)
    sets = dominant_sets(A)
    assert [m for m, _ in sets][:2] == [(0, 2, 4), (1, 3)]
    assert sets[0][1] == pytest.approx(0.9) and sets[1][1] == pytest.approx(0.8)
    assert all(5 not in m or c < 0.3 for m, c in sets)
    assert groups_from_sets(sets, 0.5) == [[0, 2, 4], [1, 3]]
    assert groups_from_sets(sets, 0.85) == [[0, 2, 4]]
    assert groups_from_sets(sets, 0.0) == [list(m) for m, _ in sets]    # the reference's rule: every set
    # nobody likes anybody: nobody is grouped; two people: one set
    assert dominant_sets(np.zeros((4, 4))) == []
    assert dominant_sets(np.array([[0, 0.7], [0.7, 0]])) == [((0, 1), pytest.approx(0.7))]
    assert dominant_sets(np.zeros((1, 1))) == [] and dominant_sets(np.zeros((0, 0))) == []


def test_dominant_sets_refuse_bad_matrices():
    with pytest.raises(ValueError, match="square"):
        dominant_sets(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="symmetric"):
        dominant_sets(np.array([[0, 0.9], [0.1, 0]]))
    with pytest.raises(ValueError, match="finite"):
        dominant_sets(np.array([[0, np.nan], [np.nan, 0]]))


def test_batched_dominant_sets_are_the_one_at_a_time_ones(rng):
    sizes = [2, 3, 6, 6, 5, 6, 1, 0, 4]
    probs = [rng.beta(0.5, 0.5, P * (P - 1)) for P in sizes]
    batched = D._frame_sets(sizes, probs, D.DS_TOL, D.DS_MAX_ITER, D.DS_SUPPORT)
    for P, p, b in zip(sizes, probs, batched):
        assert b == (dominant_sets(D._affinity_matrix(P, p)) if P >= 2 else [])


# ------------------------------------------------------------------------------ training
def test_a_short_training_run_beats_chance(trained, parts):
    _, val = parts
    h = trained.history
    assert h["epochs"] == 6 and 1 <= h["best_epoch"] <= 6 and h["select"] == "f1"
    assert h["train_loss"][-1] < h["train_loss"][0]
    # pair level: same-group pairs score higher than the others (chance: AUC 0.5)
    p = np.concatenate([trained._pair_probabilities(f.xy, f.yaw) for f in val])
    y = np.concatenate([D.pair_targets(f) for f in val])
    pos, neg = p[y == 1], p[y == 0]
    auc = (pos[:, None] > neg[None, :]).mean() + 0.5 * (pos[:, None] == neg[None, :]).mean()
    assert auc > 0.75
    # frame level: better than random affinities through the same dominant sets and tuning
    truth = [f.groups for f in val]
    mine = score_both(truth, trained.predict_frames(val, T="2/3"))["T=2/3"].f1
    rng = np.random.default_rng(0)
    sets = D._frame_sets([f.n_people for f in val], [rng.uniform(size=f.n_people * (f.n_people - 1)) for f in val],
                         D.DS_TOL, D.DS_MAX_ITER, D.DS_SUPPORT)
    chance = max(D.DanteDetector._table(val, truth, sets)["2/3"].values())
    assert mine > chance + 0.2, (mine, chance)
    assert h["val_f1_tuned"]["2/3"] == pytest.approx(mine, abs=1e-4)


def test_the_fast_table_scores_as_score_both(trained, parts):
    _, val = parts
    truth = [f.groups for f in val]
    sets = trained.frame_sets(val)
    table = D.DanteDetector._table(val, truth, sets)
    for thr in (0.0, 0.35, 0.8):
        det = [ospace_lib.groups.labels_to_groups(f.ids, D._labels(f.n_people, groups_from_sets(s, thr)))
               for f, s in zip(val, sets)]
        sc = score_both(truth, det)
        for T in ("2/3", "1"):
            assert table[T][thr] == pytest.approx(sc[f"T={T}"].f1, abs=1e-12)


def test_training_is_seeded_and_deterministic(parts):
    train, val = parts
    a = DanteDetector(**SMALL, max_epochs=2, seed=3).fit(train[::3], val[::4])
    b = DanteDetector(**SMALL, max_epochs=2, seed=3).fit(train[::3], val[::4])
    c = DanteDetector(**SMALL, max_epochs=2, seed=4).fit(train[::3], val[::4])
    sa, sb, sc = (d.net_.state_dict() for d in (a, b, c))
    assert all(np.array_equal(sa[k].numpy(), sb[k].numpy()) for k in sa)
    assert not all(np.array_equal(sa[k].numpy(), sc[k].numpy()) for k in sa)
    assert a.history["train_loss"] == b.history["train_loss"]


def test_predict_gives_the_affinity_matrix(trained, cocktail):
    f = cocktail.frames[300]
    d = trained.predict(f.xy, f.yaw)
    A = d.extras["affinity"]
    assert A.shape == (f.n_people,) * 2 and np.allclose(A, A.T) and np.allclose(np.diag(A), 1)
    assert np.all((A >= 0) & (A <= 1))
    np.testing.assert_allclose(A, trained.affinity(f.xy, f.yaw))
    assert d.groups == groups_from_sets(d.extras["dominant_sets"], trained.thresholds_[trained.T])


# ---------------------------------------------------------------------------- checkpoints
def test_checkpoint_round_trip_gives_the_same_groups(trained, cocktail, tmp_path):
    path = trained.save(tmp_path / "dante.npz")
    again = ospace_lib.load(path)
    assert isinstance(again, DanteDetector) and again.get_params() == trained.get_params()
    assert again.thresholds_ == trained.thresholds_ and again.history == trained.history
    frames = cocktail.frames[200:260]
    for T in ("2/3", "1"):
        assert again.predict_frames(frames, T=T) == trained.predict_frames(frames, T=T)
    f = frames[5]
    np.testing.assert_array_equal(again.affinity(f.xy, f.yaw), trained.affinity(f.xy, f.yaw))
    assert DanteDetector.load(path).save(tmp_path / "twice.npz").read_bytes() == path.read_bytes()


def _rewrite(src, dst, manifest_change=None, array_change=None):
    m, arrays = read_checkpoint(src, "ospace-dante")
    m = {k: v for k, v in m.items() if k not in ("format", "format_version", "kind", "arrays")}
    if manifest_change:
        manifest_change(m)
    if array_change:
        array_change(arrays)
    return write_checkpoint(dst, "ospace-dante", m, arrays)


def _set(d, key, value):
    d[key] = value


HOSTILE = [
    ("params", lambda m: m["params"].update(dense_units=[32]), None, "do not match its parameters|float32"),
    ("params", lambda m: m["params"].update(evil="__import__('os')"), None, "bad detector parameters"),
    ("params", lambda m: m["params"].update(dropout=2.0), None, "bad detector parameters"),
    ("params", lambda m: _set(m, "params", [1, 2]), None, "params must be a mapping"),
    ("thresholds", lambda m: _set(m, "thresholds", {"2/3": 0.5, "1": 7}), None, "thresholds"),
    ("thresholds", lambda m: _set(m, "thresholds", {"2/3": 0.5}), None, "thresholds"),
    ("features", lambda m: _set(m, "features", ["x", "y"]), None, "person features"),
    ("missing", lambda m: m.pop("state"), None, "lacks"),
    ("features type", lambda m: _set(m, "features", 5), None, "bad.npz: .*TypeError"),
    ("state type", lambda m: _set(m, "state", 5), None, "bad.npz: .*TypeError"),
    ("extra array", None, lambda a: a.update({"net.extra": np.zeros(3, np.float32)}), "extra"),
    ("missing array", None, lambda a: a.pop("net.out.weight"), "missing"),
    ("shape", None, lambda a: a.update({"net.out.weight": np.zeros((1, 3), np.float32)}), "float32"),
    ("dtype", None, lambda a: a.update({"net.out.bias": a["net.out.bias"].astype(np.float64)}), "float32"),
    ("nan", None, lambda a: a["net.out.weight"].__setitem__((0, 0), np.nan), "not finite"),
    ("variance", None, lambda a: a["net.dyad.2.running_var"].__setitem__(0, -1.0), "positive"),
    ("history", lambda m: _set(m, "history", [1]), None, "history must be a mapping, got list"),
]


@pytest.mark.parametrize("what,mchange,achange,message", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_or_inconsistent_checkpoints_are_refused(trained, tmp_path, what, mchange, achange, message):
    good = trained.save(tmp_path / "good.npz")
    bad = _rewrite(good, tmp_path / "bad.npz", mchange, achange)
    with pytest.raises(CheckpointError, match=message):
        ospace_lib.load(bad)


def test_files_that_are_not_dante_checkpoints_are_refused(trained, tmp_path):
    import pickle

    p = tmp_path / "pickle.npz"
    p.write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(CheckpointError):
        ospace_lib.load(p)
    good = trained.save(tmp_path / "good.npz")
    z = tmp_path / "smuggled.npz"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(z, "w") as dst:
        for n in src.namelist():
            dst.writestr(n, src.read(n))
        dst.writestr("payload.pkl", pickle.dumps(print))
    with pytest.raises(CheckpointError, match="differ from the manifest"):
        ospace_lib.load(z)
    other = write_checkpoint(tmp_path / "affinity.npz", "ospace-affinity", {}, {})
    with pytest.raises(CheckpointError, match="not 'ospace-dante'"):
        DanteDetector.load(other)
    with pytest.raises(RuntimeError, match="not fitted"):
        DanteDetector().save(tmp_path / "nothing.npz")


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("xy,yaw,message", [
    (np.array([[0.0, np.nan], [1.0, 1.0]]), np.zeros(2), "finite"),
    (np.zeros((3, 2)), np.zeros(2), "3 positions but 2 orientations"),
    (np.zeros((2, 3)), np.zeros(2), r"shape \(P, 2\)"),
    ([["a", "b"]], [0.0], "must be numbers"),
])
def test_bad_input_gives_the_contracts_errors(trained, xy, yaw, message):
    with pytest.raises(ValueError, match=message):
        trained.predict(xy, yaw)
    with pytest.raises(ValueError, match=message):
        trained.affinity(xy, yaw)
    with pytest.raises(ValueError, match=message):
        pair_features(xy, yaw)


def test_bad_arguments_are_refused(trained, cocktail):
    with pytest.raises(RuntimeError, match="not fitted"):
        DanteDetector().predict([[0, 0], [1, 0]], [0, 3])
    for kw in ({"dyad_filters": ()}, {"dense_units": (0,)}, {"context_filters": "abc"}, {"dropout": 1.0},
               {"lr": 0}, {"batch_size": 1}, {"l2": float("nan")}):
        with pytest.raises(ValueError):
            DanteDetector(**kw)
    # each named, never turned into something else: "false" is not True, True is not a width of 1
    for kw, message in (({"symmetric": "false"}, "symmetric must be True or False, got 'false'"),
                        ({"flip": "no"}, "flip must be True or False"), ({"context": 2}, "context must be True"),
                        ({"dyad_filters": [True, 3]}, "dyad_filters must be a sequence of layer widths"),
                        ({"dropout": "a"}, "dropout must be a number, got 'a'"),
                        ({"max_epochs": 2.5}, "max_epochs must be a whole number"),
                        ({"seed": 2 ** 64}, "seed must be a whole number from -9223372036854775808 to "
                                            "18446744073709551615"),       # torch's generator would overflow
                        ({"seed": 2 ** 64 + 1}, "seed must be a whole number from"),  # whole, though no float holds it
                        ({"seed": 10 ** 400}, "seed must be a whole number from"),
                        ({"threads": 0}, "threads must be a whole number at least 1")):
        with pytest.raises(ValueError, match=message):
            DanteDetector(**kw)
    d = DanteDetector(seed=np.int64(-3), flip=np.bool_(False), max_epochs=5.0, context=0)
    assert (d.seed, d.flip, d.max_epochs, d.context) == (-3, False, 5, False)
    with pytest.raises(ValueError, match="select"):
        DanteDetector().fit(cocktail.frames[:10], cocktail.frames[10:12], select="test")
    with pytest.raises(ValueError, match="no annotated groups"):
        DanteDetector().fit([cocktail.frames[0].replace(groups=None)])
    with pytest.raises(ValueError, match="T must be"):
        trained.predict([[0, 0], [1, 0]], [0, 3], T="1/2")
    one = trained.predict([[1.0, 2.0]], [0.3])
    assert one.groups == [] and one.extras["affinity"].shape == (1, 1)


# ---------------------------------------------------------------------------- DANTE's folds
def test_dantes_folds_sandwich_the_test_block():
    folds = dante_folds(320)
    ref = [((0, 64), [(64, 128)]), ((64, 128), [(32, 64), (128, 160)]), ((128, 192), [(96, 128), (192, 224)]),
           ((192, 256), [(160, 192), (256, 288)]), ((256, 320), [(192, 256)])]
    for f, (test, val) in zip(folds, ref):
        assert (f["test"].start, f["test"].stop) == test
        assert [(s.start, s.stop) for s in f["val"]] == val
        covered = sorted(i for part in [f["test"], *f["val"], *f["train"]] for i in range(320)[part])
        assert covered == list(range(320)) and sum(len(range(320)[s]) for s in f["train"]) == 192
    for n in (10, 37, 321):
        for k in range(1, 6):
            p = split_parts(n, f"cv5-dante-fold{k}")
            idx = sorted(i for part in [p["test"], *p["val"], *p["train"]] for i in range(n)[part])
            assert idx == list(range(n))
    assert split_parts(320, "cv5-dante-fold3") == {"test": folds[2]["test"], "val": folds[2]["val"],
                                                   "train": folds[2]["train"]}
    with pytest.raises(ValueError, match="fold 6 of 5"):
        split_parts(320, "cv5-dante-fold6")
    with pytest.raises(ValueError, match="unknown split"):
        split_parts(320, "cv5-dante")
    assert len(part_frames(list(range(320)), folds[1]["val"])) == 64


# --------------------------------------------------------------------------- command line
def test_train_and_predict_from_the_command_line(tmp_path, cocktail):
    from ospace_lib.cli import main

    ckpt = tmp_path / "dante.npz"
    assert main(["train", "--method", "dante", "--data", "CocktailParty", "--split", "cv5-dante-fold2",
                 "--epochs", "1", "--tune-T", "1", "--out", str(ckpt)]) == 0
    det = ospace_lib.load(ckpt)
    assert isinstance(det, DanteDetector) and det.T == "1" and det.history["epochs"] == 1
    assert det.history["train_frames"] == 192 and det.history["val_frames"] == 64
    pred = tmp_path / "pred.jsonl"
    assert main(["predict", "--method", "model", "--model", str(ckpt), "--data", "CocktailParty",
                 "--out", str(pred)]) == 0
    lines = [json.loads(x) for x in pred.read_text().splitlines()]
    assert len(lines) == len(cocktail)
    # --method dante: the same file, and only from a DANTE checkpoint
    again = tmp_path / "dante.jsonl"
    assert main(["predict", "--method", "dante", "--model", str(ckpt), "--data", "CocktailParty",
                 "--out", str(again)]) == 0
    assert again.read_text() == pred.read_text()
    assert main(["predict", "--method", "dante", "--model", "affinity", "--data", "CocktailParty",
                 "--out", str(tmp_path / "no.jsonl")]) == 2
    assert main(["predict", "--method", "dante", "--data", "CocktailParty", "--out", str(tmp_path / "no.jsonl")]) == 2
    assert not (tmp_path / "no.jsonl").exists()
    assert main(["train", "--method", "dante", "--weighted", "--data", "CocktailParty", "--out",
                 str(tmp_path / "x.npz")]) == 2


def test_the_committed_report_runs_dante_on_both_protocols_and_files():
    """reproduce trains DANTE on every fold of both protocols and both Cocktail Party files,
    scores each on the same 64-frame test block, and reproduces the authors' mean."""
    from ospace_lib.experiments.dante import FILES, PROTOCOLS, fold_rows
    from ospace_lib.reference import DANTE_MEAN
    from ospace_lib.results import load_results

    r = load_results()
    rows = fold_rows(r)
    assert rows[0][0].startswith("DANTE (its authors")
    ours = {(p, f): v for label, p, f, v in rows if label == "DANTE (ours)"}
    assert len(ours) == len(PROTOCOLS) * len(FILES) == 4
    for name, _ in FILES:
        for protocol, _ in PROTOCOLS:
            for k in range(1, 6):
                for suffix in ("", "-T1"):
                    e = r.find("dante" + suffix, f"{protocol}-fold{k}", "test", name)
                    assert e["frames"] == [64 * (k - 1), 64 * k]
                    assert 0.0 <= e["threshold"] < 1.0 and e["epoch"] >= 0
    own = ours[("DANTE's", "DS_utils")]
    mean = [sum(v[i] for v in own) / 5 for i in (0, 1)]
    assert all(abs(m - a) <= 0.03 for m, a in zip(mean, DANTE_MEAN)), (mean, DANTE_MEAN)


def test_the_committed_report_runs_the_put_forward_model_on_dantes_file_and_frames():
    """The put-forward pair model is scored on the DS_utils file too, under both protocols,
    on the same test blocks as DANTE, its predictions read from that file's frames."""
    import json

    from ospace_lib import load_dataset
    from ospace_lib.experiments.beyond import DSUTILS_CP, PUT_FORWARD
    from ospace_lib.experiments.dante import PROTOCOLS, fold_rows
    from ospace_lib.results import load_results

    r = load_results()
    pair = {(p, f) for label, p, f, _ in fold_rows(r) if label == "pair model (put forward)"}
    assert pair == {(p, f) for p in ("ours", "DANTE's") for f in ("GCFF .mat", "DS_utils")}
    ds = load_dataset(DSUTILS_CP)
    for protocol, _ in PROTOCOLS:
        for k in range(1, 6):
            for suffix in ("", "-T1"):
                e = r.find(PUT_FORWARD + suffix, f"{protocol}-fold{k}", "test", DSUTILS_CP)
                assert e["frames"] == [64 * (k - 1), 64 * k] and 0.0 < e["threshold"] < 1.0
                preds = [json.loads(x) for x in r.pred_path(e).read_text().splitlines()]
                assert [p["timestamp"] for p in preds] == [f.timestamp for f in ds.frames]
                # the DS_utils file numbers its people 1..6 (the .mat: 198..205)
                assert all(set(m) <= set(f.ids.tolist()) for p, f in zip(preds, ds.frames) for m in p["groups"])


def test_a_fold_trained_in_a_worker_process_writes_the_same_predictions(tmp_path):
    """reproduce trains DANTE's folds side by side in spawned processes: each fold is seeded
    on its own, so a worker writes byte for byte what training it here writes."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ospace_lib.experiments.dante import _train_fold

    here, there = tmp_path / "here", tmp_path / "there"
    for d in (here, there):
        (d / "preds").mkdir(parents=True)
    a = _train_fold("dsutils/CocktailParty", "cv5-dante", 2, 0, True, str(here))
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        b = pool.submit(_train_fold, "dsutils/CocktailParty", "cv5-dante", 2, 0, True, str(there)).result()
    assert [x[:2] + x[3:] for x in a] == [x[:2] + x[3:] for x in b]
    for (_, _, pa, *_), (_, _, pb, *_) in zip(a, b):
        assert Path(pa).read_bytes() == Path(pb).read_bytes() and Path(pa).stat().st_size > 0


def test_one_output_rows_score_both_T_on_the_T1_detection():
    """``fold_rows(one_output=True)`` reads both T from NAME-T1 (the detection DANTE's
    protocol keeps), GCFF from its one entry; the default keeps each T's own cut."""
    from ospace_lib.experiments.dante import fold_rows
    from ospace_lib.results import Results

    def entry(name, k, f23, f1, method="model", protocol="cv5-dante"):
        return {"name": name, "method": method, "dataset": "dsutils/CocktailParty", "split": f"{protocol}-fold{k}",
                "part": "test", "frames": [64 * (k - 1), 64 * k], "pred_file": f"reports/preds/{name}.jsonl",
                "T=2/3": {"f1": f23}, "T=1": {"f1": f1}}

    ex = []
    for k in range(1, 6):
        ex += [entry("dante", k, 0.9, 0.1), entry("dante-T1", k, 0.8, 0.7),
               entry("gcff", k, 0.84, 0.64, "gcff", "cv5")]
    per_T = {lbl: v for lbl, p, f, v in fold_rows(Results(ex)) if p != "ours"}
    one = {lbl: v for lbl, p, f, v in fold_rows(Results(ex), one_output=True) if p != "ours"}
    assert per_T["DANTE (ours)"] == [(0.9, 0.7)] * 5
    assert one["DANTE (ours)"] == [(0.8, 0.7)] * 5
    assert one["GCFF"] == per_T["GCFF"] == [(0.84, 0.64)] * 5  # one detection already
    assert one["DANTE (its authors' saved results)"] == per_T["DANTE (its authors' saved results)"]


def test_the_committed_report_scores_the_t1_detection_at_both_T():
    """The report's one-detection table: the put-forward model on DANTE's file and protocol
    scores both T on its T=1 files; at T=1 it is the per-T table's value."""
    from ospace_lib.experiments.beyond import DSUTILS_CP, PUT_FORWARD
    from ospace_lib.experiments.dante import fold_rows
    from ospace_lib.results import load_results

    r = load_results()
    one = {(lbl, p, f): v for lbl, p, f, v in fold_rows(r, one_output=True)}
    per_T = {(lbl, p, f): v for lbl, p, f, v in fold_rows(r)}
    key = ("pair model (put forward)", "DANTE's", "DS_utils")
    for k, (a, b) in enumerate(one[key], 1):
        e = r.find(PUT_FORWARD + "-T1", f"cv5-dante-fold{k}", "test", DSUTILS_CP)
        assert (a, b) == (e["T=2/3"]["f1"], e["T=1"]["f1"])
        assert b == per_T[key][k - 1][1]
    assert one[("GCFF", "—", "DS_utils")] == per_T[("GCFF", "—", "DS_utils")]


def test_the_fold_figure_sets_each_file_apart(tmp_path):
    """The fold figure has a row of panels a protocol and file, and the authors' saved
    results (DS_utils file) stand only beside the rows run on that file; without runs it
    writes nothing."""
    from ospace_lib.experiments.figures import _folds
    from ospace_lib.results import load_results

    results = {"experiments": load_results().experiments}
    panels = _folds(tmp_path / "fold_f1.png", results)
    assert (tmp_path / "fold_f1.png").stat().st_size > 0
    mat, text = panels["our protocol, GCFF .mat file"], panels["DANTE's protocol, DS_utils file"]
    authors = "DANTE (its authors' saved results)"
    assert authors in text and authors not in mat
    assert {"GCFF", "DANTE (ours)", "pair model (put forward)"} <= set(mat) & set(text)
    assert _folds(tmp_path / "none.png", {"experiments": []}) is None and not (tmp_path / "none.png").exists()
    mat_only = [e for e in results["experiments"] if e["dataset"] == "CocktailParty"]
    assert list(_folds(tmp_path / "mat.png", {"experiments": mat_only})) == ["our protocol, GCFF .mat file"]


def test_a_crowd_is_scored_a_block_at_a_time_and_one_too_large_refused(trained, monkeypatch):
    """Every pair reads everyone else: P^3 cells. A frame of more than BLOCK cells is
    scored a block of pairs at a time (the same probabilities, to float rounding); past
    MAX_PEOPLE people, a message instead of running out of memory."""
    rng = np.random.default_rng(4)
    xy, yaw = rng.uniform(0, 12, (30, 2)), rng.uniform(-np.pi, np.pi, 30)
    whole = trained._pair_probabilities(xy, yaw)
    monkeypatch.setattr(D, "BLOCK", 5 * 28)                # blocks of five pairs (each reads 28 others)
    np.testing.assert_allclose(trained._pair_probabilities(xy, yaw), whole, atol=1e-6)
    assert trained.predict(xy, yaw).groups is not None
    monkeypatch.setattr(D, "MAX_PEOPLE", 29)
    with pytest.raises(ValueError, match=r"^30 people: DANTE scores each of the P\(P-1\) pairs .* at most 29 people"):
        trained.predict(xy, yaw)
    frame = Frame(timestamp=3, ids=np.arange(30), xy=xy, yaw=yaw)
    with pytest.raises(ValueError, match=r"^the frame at timestamp 3: 30 people"):
        trained.predict_frames([frame])
