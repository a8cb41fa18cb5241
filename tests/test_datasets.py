import re

import numpy as np
import pytest
import scipy.io as sio

from ospace_lib.datasets import (DatasetError, Frame, find_dataset, load_dataset, seq_split,
                                 check_positions, sequential_folds, wrap_angle)


def test_cocktail_party_as_published(cocktail):
    assert len(cocktail) == 320
    assert cocktail.extent == (0.0, 0.0, 5.0, 6.0) and cocktail.extent_source == "FoV"
    assert cocktail.stride == pytest.approx(0.70) and cocktail.mdl == pytest.approx(3.0)
    ts = [f.timestamp for f in cocktail]
    assert ts == sorted(ts)
    # 231 of the 320 annotated frames have exactly one conversational group (a fact the lessons use)
    assert sum(len(f.conversational_groups) == 1 for f in cocktail) == 231
    for f in cocktail:
        assert f.n_people in (5, 6)  # six people; a few frames miss one detection
        assert np.all(f.yaw > -np.pi) and np.all(f.yaw <= np.pi)
        assert np.all((f.xy >= -0.5) & (f.xy <= 6.5))  # metres, not centimetres
    # annotated members without features are kept (and reported), not dropped
    assert cocktail.notes and all("kept" in n for n in cocktail.notes)


def test_dsutils_cocktail_party_matches_gcff_copy(cocktail, load_named):
    other = load_named("dsutils/CocktailParty")  # the same annotations, in metres, DS_utils text
    assert len(other) == len(cocktail) == 320
    for a, b in zip(cocktail, other):
        assert sorted(map(len, a.conversational_groups)) == sorted(map(len, b.conversational_groups))


def test_coffee_break_and_salsa(load_named):
    s1 = load_named("CoffeeBreak/Seq1")
    assert len(s1) == 45 and s1.extent_source == "data"
    assert s1.stride == pytest.approx(0.5)
    s2 = load_named("CoffeeBreak/Seq2")
    assert len(s2) == 74 and s2.extent == pytest.approx((-1.8, 1.0, 4.8, 4.5))
    assert max(f.n_people for f in s2) == 14
    salsa = load_named("SALSA")
    assert len(salsa) == 1143  # 1145 feature lines, two without annotation
    assert salsa.stride is None
    assert max(f.n_people for f in salsa) == 18
    assert sum("singleton" in n for n in salsa.notes) == 3
    body = load_dataset(find_dataset("SALSA"), angle="body")
    assert not np.allclose(body[0].yaw, salsa[0].yaw)
    everything = load_dataset(find_dataset("SALSA"), annotated_only=False)
    assert len(everything) == 1145 and sum(f.annotated for f in everything) == 1143
    ts = [f.timestamp for f in everything]
    assert ts == sorted(ts)


def test_a_frame_keeps_its_own_copy_of_the_positions():
    """A robot that refills one buffer every frame must not rewrite the frames it built."""
    buf = np.array([[0.0, 0.0], [1.2, 0.0]])
    yaw = np.array([0.0, np.pi])
    a = Frame(timestamp=0, ids=[1, 2], xy=buf, yaw=yaw)
    buf[:] = [[5.0, 5.0], [9.0, 9.0]]
    yaw[:] = 1.0
    np.testing.assert_array_equal(a.xy, [[0.0, 0.0], [1.2, 0.0]])
    np.testing.assert_allclose(a.yaw, [0.0, np.pi])


def test_wrap_angle_interval():
    a = wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.0, 2 * np.pi - 1e-9, -4.76])
    assert np.all(a > -np.pi) and np.all(a <= np.pi)
    assert a[0] == pytest.approx(np.pi) and a[1] == pytest.approx(np.pi)
    assert a[5] == pytest.approx(-4.76 + 2 * np.pi)


def test_splits():
    s = seq_split(320)
    assert (s["train"], s["val"], s["test"]) == (slice(0, 256), slice(256, 288), slice(288, 320))
    folds = sequential_folds(320, 5)
    tests = [f["test"] for f in folds]
    assert tests == [slice(i * 64, (i + 1) * 64) for i in range(5)]
    for f in folds:
        covered = set(range(320)[f["test"]]) | set(range(320)[f["val"]])
        for tr in f["train"]:
            part = set(range(320)[tr])
            assert not part & covered
            covered |= part
        assert covered == set(range(320))


def test_dantes_protocol_in_sequential_folds():
    """DANTE's folds: the same test blocks, validation the 32 frames each side of the block
    (64 after the first, 64 before the last), 192 training frames; every frame in one part."""
    ours, dante = sequential_folds(320, 5), sequential_folds(320, 5, protocol="dante")
    assert [f["test"] for f in dante] == [f["test"] for f in ours]
    assert dante[0]["val"] == [slice(64, 128)] and dante[4]["val"] == [slice(192, 256)]
    assert dante[2]["val"] == [slice(96, 128), slice(192, 224)]
    assert dante[2]["train"] == [slice(0, 96), slice(224, 320)]
    for f in dante:
        parts = [f["test"], *f["val"], *f["train"]]
        idx = sorted(i for p in parts for i in range(320)[p])
        assert idx == list(range(320))
        assert sum(len(range(320)[p]) for p in f["train"]) == 192
    with pytest.raises(ValueError, match="unknown fold protocol 'sandwich'"):
        sequential_folds(320, 5, protocol="sandwich")
    with pytest.raises(ValueError, match="at least 2k"):
        sequential_folds(9, 5, protocol="dante")


def test_find_dataset_errors(tmp_path, monkeypatch):
    monkeypatch.setenv("OSPACE_DATA", str(tmp_path))
    monkeypatch.setenv("OSPACE_CACHE", str(tmp_path / "cache"))
    with pytest.raises(DatasetError, match="fetch CocktailParty downloads it; or set OSPACE_DATA"):
        find_dataset("CocktailParty")
    with pytest.raises(DatasetError, match="fetch dsutils/CocktailParty downloads it"):   # DANTE's file
        find_dataset("dsutils/CocktailParty")
    with pytest.raises(DatasetError, match=r"known names: CocktailParty, .*dsutils/CocktailParty; or set OSPACE_DATA"):
        find_dataset("NoSuchDataset")
    with pytest.raises(DatasetError, match="no such dataset folder"):
        find_dataset(tmp_path / "absent")
    for folder in ("my_room/", "./my_room", "../my_room"):       # written as a folder: not a name to look up
        with pytest.raises(DatasetError, match=rf"^{re.escape(folder)}: no such dataset folder \(from "):
            find_dataset(folder)


def test_a_missing_dataset_skips_locally_and_fails_under_ci(tmp_path, monkeypatch):
    from conftest import require_dataset, under_ci

    monkeypatch.setenv("OSPACE_DATA", str(tmp_path))
    monkeypatch.setenv("OSPACE_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="dataset 'SALSA' not found"):
        require_dataset("SALSA")
    for value in ("true", "True", "1", "yes"):
        monkeypatch.setenv("CI", value)
        assert under_ci()
        with pytest.raises(pytest.fail.Exception, match=rf"under CI \(CI='{value}'\).*dataset 'SALSA' not found"
                                                         rf".*OSPACE_DATA \(now '{tmp_path}'\)"):
            require_dataset("SALSA")
    for value in ("", "false", "0"):
        assert not under_ci({"CI": value})


# ------------------------------------------------------------------------------ bad input


def _gcff(tmp_path, frames, gt, ts=None, gts=None, extra=None):
    d = tmp_path / "ds"
    d.mkdir(exist_ok=True)
    feats = np.empty((1, len(frames)), dtype=object)
    for k, f in enumerate(frames):
        feats[0, k] = np.asarray(f, dtype=float)
    groups = np.empty((1, len(gt)), dtype=object)
    for k, gs in enumerate(gt):
        cell = np.empty((1, len(gs)), dtype=object)
        for j, g in enumerate(gs):
            cell[0, j] = np.asarray([g], dtype=float)
        groups[0, k] = cell
    ts = np.arange(1, len(frames) + 1) if ts is None else np.asarray(ts)
    gts = np.arange(1, len(gt) + 1) if gts is None else np.asarray(gts)
    sio.savemat(d / "features.mat", {"features": feats, "timestamp": ts[None], **(extra or {})})
    sio.savemat(d / "groundtruth.mat", {"GTgroups": groups, "GTtimestamp": gts[None]})
    return d


GOOD = [[1, 100, 100, 0.0], [2, 200, 100, np.pi], [3, 150, 300, 1.0]]


def test_small_gcff_folder_loads(tmp_path):
    d = _gcff(tmp_path, [GOOD, GOOD], [[[1, 2], [3]], [[1, 2, 3]]])
    ds = load_dataset(d)
    assert len(ds) == 2 and ds[0].groups == ((1, 2), (3,))
    assert ds[0].xy[1].tolist() == [2.0, 1.0]


@pytest.mark.parametrize("bad,match", [
    ([[1, np.nan, 100, 0.0], [2, 200, 100, 0.0]], "non-finite"),
    ([[1, 100, 100, np.inf], [2, 200, 100, 0.0]], "non-finite"),
    ([[1, 100, 100, 0.0], [1, 200, 100, 0.0]], r"duplicate person ids \[1\]"),
    ([[1.5, 100, 100, 0.0], [2, 200, 100, 0.0]], r"person ids must be integers \(whole numbers\), got \[1.5\]"),
    ([[1, 100, 100]], "N x 4"),
])
def test_bad_gcff_frames_name_file_and_frame(tmp_path, bad, match):
    d = _gcff(tmp_path, [GOOD, bad], [[[1, 2]], [[1, 2]]])
    with pytest.raises(DatasetError, match=match) as e:
        load_dataset(d)
    assert "features.mat" in str(e.value) and "frame 2" in str(e.value)


def test_gcff_frames_out_of_time_order_load_in_time_order(tmp_path):
    """As the text files' frames are: a split in time order must not follow the file's."""
    other = [[1, 100, 100, 0.0], [2, 200, 100, np.pi]]
    d = _gcff(tmp_path, [GOOD, other, GOOD], [[[1, 2]], [[1, 2]], [[1, 2, 3]]], ts=[12, 10, 11], gts=[12, 10, 11])
    ds = load_dataset(d)
    assert [f.timestamp for f in ds] == [10, 11, 12] and ds[0].n_people == 2 and ds[1].groups == ((1, 2, 3),)


def test_an_empty_group_row_holds_nobody_and_is_left_out(tmp_path):
    d = _gcff(tmp_path, [GOOD], [[[1, 2], [], [3]]])
    assert load_dataset(d)[0].groups == ((1, 2), (3,))


def test_complex_gcff_features_are_refused_not_cut_to_their_real_part(tmp_path):
    d = _gcff(tmp_path, [GOOD, GOOD], [[[1, 2]], [[1, 2]]])
    for values, word in ((np.asarray(GOOD, dtype=complex) + [0, 0, 0, 2j], "complex"),):
        feats = np.empty((1, 2), dtype=object)
        feats[0, 0], feats[0, 1] = np.asarray(GOOD, dtype=float), values
        sio.savemat(d / "features.mat", {"features": feats, "timestamp": np.array([[1, 2]])})
        with pytest.raises(DatasetError, match=rf"features.mat: frame 2 \(timestamp 2\): features are {word} values"):
            load_dataset(d)


def test_gt_timestamp_without_features(tmp_path):
    d = _gcff(tmp_path, [GOOD], [[[1, 2]], [[1, 2]]], gts=[1, 7])
    with pytest.raises(DatasetError, match=r"groundtruth.mat: annotated frame 2 \(timestamp 7\): no features"):
        load_dataset(d)


def test_person_in_two_groups(tmp_path):
    d = _gcff(tmp_path, [GOOD], [[[1, 2], [2, 3]]])
    with pytest.raises(DatasetError, match="person 2 is in two groups"):
        load_dataset(d)


def test_wrong_and_missing_mat_variables(tmp_path):
    d = _gcff(tmp_path, [GOOD], [[[1, 2]]])
    sio.savemat(d / "features.mat", {"feats": np.zeros(3)})
    with pytest.raises(DatasetError, match=r"features.mat: variable 'features' missing"):
        load_dataset(d)
    d = _gcff(tmp_path, [GOOD], [[[1, 2]]])
    (d / "groundtruth.mat").unlink()
    with pytest.raises(DatasetError, match="groundtruth.mat: file not found"):
        load_dataset(d)


@pytest.mark.parametrize("fmt,truth", [("gcff", "groundtruth.mat"), ("dsutils", "group_names.txt")])
def test_a_recording_without_annotations(synthetic, tmp_path, fmt, truth):
    """No ground-truth file: every frame loads unannotated with annotated_only=False; by
    default an error that names the file and says how to load the frames."""
    import shutil

    d = tmp_path / fmt
    shutil.copytree(getattr(synthetic, fmt), d)
    (d / truth).unlink()
    with pytest.raises(DatasetError, match=rf"{truth}: file not found: .*annotated_only=False.*--all-frames"):
        load_dataset(d)
    ds = load_dataset(d, annotated_only=False)
    assert [f.timestamp for f in ds] == [f.timestamp for f in synthetic.frames]
    assert not any(f.annotated for f in ds)
    assert [f.xy.tolist() for f in ds] == [f.xy.tolist() for f in synthetic.frames]


def test_no_frames_or_none_annotated_is_an_error(tmp_path):
    d = _ds(tmp_path, "", "")
    with pytest.raises(DatasetError, match="features.txt: no frames in the file"):
        load_dataset(d, annotated_only=False)
    d = _ds(tmp_path, "1.0 ID_001 1 2 0.5\n2.0 ID_001 1 2 0.5\n", "\n")
    with pytest.raises(DatasetError, match=r"group_names.txt: none of the 2 frames of features.txt is annotated"):
        load_dataset(d)
    assert len(load_dataset(d, annotated_only=False)) == 2
    g = _gcff(tmp_path, [], [])
    with pytest.raises(DatasetError, match="features.mat: no frames in the file"):
        load_dataset(g)


def test_truncated_mat(tmp_path):
    d = _gcff(tmp_path, [GOOD, GOOD], [[[1, 2]], [[1, 2]]])
    raw = (d / "features.mat").read_bytes()
    (d / "features.mat").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DatasetError, match="features.mat"):
        load_dataset(d)


def _ds(tmp_path, feats, groups):
    d = tmp_path / "txt"
    d.mkdir(exist_ok=True)
    (d / "features.txt").write_text(feats)
    (d / "group_names.txt").write_text(groups)
    return d


def test_dsutils_small_and_padding(tmp_path):
    d = _ds(tmp_path, "1.0 ID_001 1 2 0.5 ID_0010 2 2 3.5 fake fake fake fake\n2.0 ID_001 1 2 7.25\n",
            "1.0 < ID_001 ID_0010 >\n2.0 < ID_001 >\n")
    ds = load_dataset(d)
    assert ds[0].ids.tolist() == [1, 10]
    assert ds[0].groups == ((1, 10),) and ds[1].groups == ((1,),)
    assert ds[1].yaw[0] == pytest.approx(7.25 - 2 * np.pi)  # 7.25, not 7: a whole 7 would look like degrees


def test_a_text_line_with_a_timestamp_alone_is_a_frame_with_nobody(tmp_path):
    """As a .mat file's empty cell is: a robot's tracker sees an empty room now and then."""
    d = _ds(tmp_path, "1.0 ID_001 1 2 0.5 ID_002 2 2 3.5\n2.0\n3.0 fake fake fake fake\n",
            "1.0 < ID_001 ID_002 >\n2.0\n3.0\n")
    ds = load_dataset(d)
    assert [f.n_people for f in ds] == [2, 0, 0] and ds[1].groups == () and ds[1].xy.shape == (0, 2)


def test_timestamps_finer_than_a_float_stay_as_the_file_spells_them(tmp_path):
    """Two timestamps that differ past a float's digits are two frames, and a prediction
    file written from them matches each back. Then every timestamp of the file stays a
    string, so that they sort and compare with each other."""
    from ospace_lib.predictions import read_predictions, score_prediction_file, write_predictions

    a, b = "1699999999.1234567891", "1699999999.1234567892"
    d = _ds(tmp_path, f"{a} ID_001 1 2 0.5 ID_002 2 2 3.5\n{b} ID_001 1 2 0.5 ID_002 2 2 3.5\n"
                      f"1699999999.5 ID_001 1 2 0.5\n", f"{a} < ID_001 ID_002 >\n{b} < ID_001 > < ID_002 >\n"
                                                         f"1699999999.5 < ID_001 >\n")
    ds = load_dataset(d)
    assert [f.timestamp for f in ds] == [a, b, "1699999999.5"]      # one type a file: they still sort
    pred = write_predictions(tmp_path / "p.jsonl", ds.frames, [[(1, 2)], [], []])
    assert len(read_predictions(pred)) == 3
    assert score_prediction_file(ds, pred)["T=1"]["f1"] == 1.0


def test_a_byte_order_mark_is_not_part_of_the_first_timestamp(tmp_path):
    # Windows editors save UTF-8 with a BOM; it was read as part of '1.0' ("not a number")
    d = _ds(tmp_path, "\ufeff1.0 ID_001 1 2 0.5 ID_002 2 2 3.5\n", "\ufeff1.0 < ID_001 ID_002 >\n")
    ds = load_dataset(d)
    assert ds[0].timestamp == 1.0 and ds[0].groups == ((1, 2),)


@pytest.mark.parametrize("feats,groups,match", [
    ("1.0 ID_001 1 x 0.5\n", "1.0 < ID_001 >\n", r"features.txt: line 1: y 'x' is not a number"),
    ("1.0 ID_001 1 2 0.5\n2.0 ID_001 nan 2 0.5\n", "1.0 < ID_001 >\n", r"features.txt: line 2: non-finite"),
    ("1.0 ID_001 1 2 0.5 ID_001 2 2 0\n", "1.0 < ID_001 >\n", r"features.txt: line 1: duplicate person ids \[1\]"),
    ("1.0 P1 1 2 0.5\n", "1.0 < ID_001 >\n", r"features.txt: line 1"),
    ("1.0 ID_001 1 2\n", "1.0 < ID_001 >\n", r"features.txt: line 1"),
    ("1.0 ID_001 1 2 0.5\n", "1.0 < ID_001 \n", r"group_names.txt: line 1: group not closed"),
    ("1.0 ID_001 1 2 0.5\n", "1.0 ID_001 >\n", r"group_names.txt: line 1: id 'ID_001' outside"),
    ("1.0 ID_001 1 2 0.5\n", "1.0 < ID_001 >\n5.0 < ID_001 >\n", r"group_names.txt: line 2: timestamp 5.0 has no line"),
    ("1.0 ID_001 1 2 0.5\nnan ID_001 1 2 0.5\n", "1.0 < ID_001 >\n",
     r"features.txt: line 2: timestamp 'nan' is not a finite number"),
    ("1.0 ID_001 1 2 0.5\n", "1.0 < ID_001 >\ninf < ID_001 >\n",
     r"group_names.txt: line 2: timestamp 'inf' is not a finite number"),
    ("1.0 ID_99999999999999999999999 1 2 0.5\n", "1.0 < ID_001 >\n",
     r"features.txt: line 1: person id 'ID_99999999999999999999999' is too large"),
    # one time spelled two ways is one time: a second line for it, not a second frame
    ("1 ID_001 1 2 0.5\n1.0 ID_001 1 2 0.5\n", "1 < ID_001 >\n",
     r"features.txt: line 2: timestamp 1.0 appears twice \(first on line 1\)"),
    ("1.0 ID_001 1 2 0.5\n", "1 < ID_001 >\n1.0 < ID_001 >\n",
     r"group_names.txt: line 2: timestamp 1.0 annotated twice \(first on line 1\)"),
])
def test_bad_dsutils_lines(tmp_path, feats, groups, match):
    d = _ds(tmp_path, feats, groups)
    with pytest.raises(DatasetError, match=match):
        load_dataset(d)


def test_timestamps_match_by_value_as_prediction_files_do(tmp_path):
    """``01`` in features.txt is the frame that group_names.txt calls ``1``."""
    d = _ds(tmp_path, "01 ID_001 1 2 0.5 ID_002 2 2 3.5\n2 ID_001 1 2 0.5\n", "1 < ID_001 ID_002 >\n2.0 < ID_001 >\n")
    ds = load_dataset(d)
    assert [f.groups for f in ds] == [((1, 2),), ((1,),)]


def test_long_integer_timestamps_stay_apart_and_score_back(tmp_path):
    """Nanosecond timestamps one apart are two frames (a float would merge them), and a
    prediction file written for them is matched back frame by frame."""
    from ospace_lib.predictions import groups_for_frames, read_predictions, write_predictions

    a, b = 1702900000123456789, 1702900000123456790
    d = _ds(tmp_path, f"{a} ID_001 1 2 0.5 ID_002 2 2 3.5\n{b} ID_001 1 2 0.5\n",
            f"{a} < ID_001 ID_002 >\n{b} < ID_001 >\n")
    ds = load_dataset(d)
    assert [f.timestamp for f in ds] == [a, b] and [f.groups for f in ds] == [((1, 2),), ((1,),)]
    pred = write_predictions(tmp_path / "p.jsonl", ds.frames, [[(1, 2)], []])
    assert groups_for_frames(read_predictions(pred), ds.frames) == [[(1, 2)], []]
    (tmp_path / "late").mkdir()
    d2 = _ds(tmp_path / "late", f"{b} ID_001 1 2 0.5\n{a} ID_001 1 2 0.5 ID_002 2 2 3.5\n",   # lines out of order
             f"{a} < ID_001 ID_002 >\n{b} < ID_001 >\n")
    assert [f.timestamp for f in load_dataset(d2)] == [a, b]                           # in time order, exactly
    bom = tmp_path / "bom.jsonl"                 # the same file saved by an editor that adds a BOM
    bom.write_bytes(b"\xef\xbb\xbf" + pred.read_bytes())
    assert groups_for_frames(read_predictions(bom), ds.frames) == [[(1, 2)], []]


def test_a_mat_file_in_metres_is_flagged(tmp_path):
    """GCFF .mat files hold centimetres; one written in metres puts everyone in one spot."""
    import warnings

    from ospace_lib.validation import UnitsWarning

    metres = [[1, 1.0, 1.0, 0.0], [2, 2.0, 1.0, np.pi], [3, 1.5, 3.0, 1.0]]
    d = _gcff(tmp_path, [metres, metres], [[[1, 2], [3]], [[1, 2, 3]]])
    with pytest.warns(UnitsWarning, match=r"features.mat: positions look like metres: multiply by 100 .*2 of 2 frames"):
        load_dataset(d)
    (tmp_path / "cm").mkdir()
    d = _gcff(tmp_path / "cm", [GOOD, GOOD], [[[1, 2], [3]], [[1, 2, 3]]])   # the same people in centimetres
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        load_dataset(d)


def test_an_unknown_angle_is_refused_for_either_format(tmp_path):
    d = _gcff(tmp_path, [GOOD], [[[1, 2]]])
    with pytest.raises(ValueError, match="angle must be 'head' or 'body', got 'x'"):
        load_dataset(d, angle="x")
    # body orientations from a file that has one orientation a person: refused, not the head's given
    with pytest.raises(ValueError, match=r"features.mat has one orientation per person; leave angle='head'"):
        load_dataset(d, angle="body")
    t = _ds(tmp_path, "1 ID_1 1.0 1.0 0.0 ID_2 2.0 1.0 3.1\n", "1 < ID_1 ID_2 >\n")
    assert len(load_dataset(t)) == 1
    with pytest.raises(ValueError, match=r"features.txt: angle='body' .* one orientation per person"):
        load_dataset(t, angle="body")


def test_a_mat_timestamp_must_be_finite(tmp_path):
    d = _gcff(tmp_path, [GOOD, GOOD], [[[1, 2]]], ts=[1.0, np.nan], gts=[1.0])
    with pytest.raises(DatasetError, match=r"features.mat: frame 2: timestamp nan is not a finite number"):
        load_dataset(d)


def test_frame_validation():
    with pytest.raises(ValueError, match="frame 0: 1 positions but 2 orientations"):
        Frame(timestamp=0, ids=[1, 2], xy=[[0, 0]], yaw=[0, 0])
    with pytest.raises(ValueError, match=r"frame 12.5: positions and orientations must be finite"):
        Frame(timestamp=12.5, ids=[1, 2], xy=[[0, np.nan], [1, 0]], yaw=[0, 3])
    for bad in (float("nan"), np.inf, np.float32("nan"), "nan"):    # it would match no frame, and write no JSON
        with pytest.raises(ValueError, match="the timestamp is not a finite number"):
            Frame(timestamp=bad, ids=[1, 2], xy=[[0, 0], [1, 0]], yaw=[0, 3])
    f = Frame(timestamp=0, ids=[1, 2, 3], xy=np.zeros((3, 2)), yaw=[0, 0, 0], groups=((3, 1), (2,)))
    assert f.conversational_groups == [(3, 1)]
    assert f.group_labels().tolist() == [0, 1, 0]
    # an annotated member without features (as in Cocktail Party) is skipped
    g = Frame(timestamp=0, ids=[1, 2], xy=np.zeros((2, 2)), yaw=[0, 0], groups=((1, 2, 9),))
    assert g.group_labels().tolist() == [0, 0]


def test_positions_are_checked_not_reshaped():
    xy = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    got, yaw = check_positions(xy.tolist(), [0, 1, 2])
    assert got.shape == (3, 2) and np.array_equal(got, xy) and yaw.dtype == float
    assert check_positions([], [])[0].shape == (0, 2)
    # a transposed (2, P) array has as many numbers as (P, 2): it must be refused, not reshaped
    for bad_xy, bad_yaw, match in [(xy.T, [0, 1, 2], r"shape \(P, 2\).*\(2, 3\)"),
                                   (np.zeros((3, 3)), [0, 1, 2], r"shape \(P, 2\)"),
                                   (xy, np.zeros((3, 1)), r"orientations must have shape \(P,\)"),
                                   (xy, [0, 1], "3 positions but 2 orientations"),
                                   (xy, [0, np.nan, 2], "finite"),
                                   ([["a", 1]], [0], "must be numbers")]:
        with pytest.raises(ValueError, match=match):
            check_positions(bad_xy, bad_yaw)
    with pytest.raises(ValueError, match=r"shape \(P, 2\)"):
        Frame(timestamp=0, ids=[1, 2, 3], xy=xy.T, yaw=[0, 0, 0])
    with pytest.raises(ValueError, match="frame 7: 2 ids for 3 people"):
        Frame(timestamp=7, ids=[1, 2], xy=xy, yaw=[0, 0, 0])


# ------------------------------------------------------------------------ synthetic data
# tests/synthetic.py writes the same frames in both formats; these run with or without
# the real datasets.


@pytest.mark.parametrize("fmt", ["gcff", "dsutils"])
def test_synthetic_dataset_loads_back_exactly(synthetic, fmt):
    folder = getattr(synthetic, fmt)
    ds = load_dataset(folder)
    truth = synthetic.annotated
    assert len(ds) == len(truth) == 5
    assert [f.timestamp for f in ds] == [f.timestamp for f in truth] == [101, 102, 103, 104, 105]
    for f, t in zip(ds, truth):
        assert f.ids.dtype == np.int64 and f.ids.tolist() == t.ids.tolist()
        # metres: the GCFF copy is in centimetres and is divided by 100, the text copy is metres
        assert f.xy.tolist() == t.xy.tolist()
        assert np.all(f.yaw > -np.pi) and np.all(f.yaw <= np.pi)
        assert np.allclose(f.yaw, t.yaw, rtol=0, atol=1e-12)        # the raw angles were a turn off
        assert not np.allclose(t.yaw_raw, t.yaw)                     # (some of them really were)
        assert f.groups == t.groups
    assert ds[3].conversational_groups == [] and ds[4].n_people == 6
    everything = load_dataset(folder, annotated_only=False)
    assert [f.timestamp for f in everything] == [f.timestamp for f in synthetic.frames]
    assert [f.annotated for f in everything] == [True] * 5 + [False]
    assert everything[-1].groups is None and everything[-1].xy.tolist() == synthetic.frames[-1].xy.tolist()
    assert ds.notes == []


def test_synthetic_dataset_metadata(synthetic):
    g = load_dataset(synthetic.gcff)
    assert g.units == "cm" and g.extent == synthetic.extent and g.extent_source == "FoV"
    assert g.stride == pytest.approx(synthetic.stride) and g.mdl == pytest.approx(synthetic.mdl)
    t = load_dataset(synthetic.dsutils)
    assert t.units == "m" and t.extent_source == "data" and t.stride is None
    assert t.extent[0] <= min(f.xy[:, 0].min() for f in t) and t.extent[3] >= max(f.xy[:, 1].max() for f in t)
    body = load_dataset(synthetic.dsutils, angle="body")
    for f, t in zip(body, synthetic.annotated):
        assert np.allclose(f.yaw, wrap_angle(t.body_raw), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="angle must be 'head' or 'body'"):
        load_dataset(synthetic.dsutils, angle="torso")


def test_synthetic_dataset_is_seeded(tmp_path, synthetic):
    from synthetic import write_synthetic

    again = write_synthetic(tmp_path / "again", seed=0)
    other = write_synthetic(tmp_path / "other", seed=1)
    for name in ("features.txt", "group_names.txt"):
        assert (again.dsutils / name).read_bytes() == (synthetic.dsutils / name).read_bytes()
    assert (other.dsutils / "features.txt").read_bytes() != (synthetic.dsutils / "features.txt").read_bytes()
    assert [f.groups for f in other.frames] == [f.groups for f in synthetic.frames]


def test_bad_gcff_settings_fractional_ids_and_odd_numbers_are_refused(tmp_path):
    """A settings_gc.mat that is not two positive numbers, a group member 199.4, and a number
    that Python's float() would read but a data file does not mean ("3_5", non-ASCII digits)."""
    d = _gcff(tmp_path, [GOOD], [[[1, 2]]])
    assert load_dataset(d).stride is None
    for settings, message in (({"stride": np.zeros((0, 0)), "mdl": [[300.0]]}, r"'stride' must be one number"),
                              ({"stride": [[-70.0]], "mdl": [[300.0]]}, r"'stride' must be a positive finite"),
                              ({"stride": [[70.0]], "mdl": [[np.nan]]}, r"'mdl' must be a positive finite")):
        sio.savemat(d / "settings_gc.mat", settings)
        with pytest.raises(DatasetError, match=r"settings_gc.mat: " + message):
            load_dataset(d)
    sio.savemat(d / "settings_gc.mat", {"stride": [[70.0]], "mdl": [[30000.0]]})
    assert (load_dataset(d).stride, load_dataset(d).mdl) == (0.7, 3.0)
    (tmp_path / "frac").mkdir()
    f = _gcff(tmp_path / "frac", [GOOD], [[[1, 2.4]]])
    with pytest.raises(DatasetError, match=r"groundtruth.mat: .*person id 2.4 is not a whole number"):
        load_dataset(f)
    for k, tok in enumerate(("3_5", "\u0663.5")):
        (tmp_path / f"odd{k}").mkdir()
        t = _ds(tmp_path / f"odd{k}", f"1 ID_1 {tok} 1.0 0.0 ID_2 2.0 1.0 3.1\n", "1 < ID_1 ID_2 >\n")
        with pytest.raises(DatasetError, match=r"features.txt: line 1: x .* is not a number"):
            load_dataset(t)


@pytest.mark.parametrize("fractions,match", [
    ((-0.1, 0.5, 0.6), "three numbers in"),       # a negative share overlapped train with test
    ((60, 10, 30), "three numbers in"),           # percentages: train took every frame
    ((0.6, 0.4, 0.0), "three numbers in"),        # no test part
    ((0.8, 0.1), "three numbers in"),
])
def test_seq_split_refuses_fractions_that_overlap_or_leave_a_part_empty(fractions, match):
    with pytest.raises(ValueError, match=match):
        seq_split(100, fractions)
    with pytest.raises(ValueError, match=r"leave a part empty: train 4, val 0, test 1 frames"):
        seq_split(5, (0.8, 0.05, 0.15))
    assert seq_split(100, (0.6, 0.2, 0.2)) == {"train": slice(0, 60), "val": slice(60, 80), "test": slice(80, 100)}
