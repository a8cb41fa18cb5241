"""The boundary checks of ospace_lib.validation: person ids, and units that look wrong."""

import dataclasses
import warnings

import numpy as np
import pytest

from ospace_lib.baselines.gcff import GCFF
from ospace_lib.datasets import DatasetError, Frame, load_dataset
from ospace_lib.validation import (CM_SUSPECT_M, UNIT_FIXES, UnitsWarning, check_ids, check_positions,
                                   units_problems)

from conftest import detect_groups, gcff_labels, pretrained_detector, require_dataset
from synthetic import write_dsutils, write_gcff

CM = "positions look like centimetres: divide by 100"
DEG = "orientations look like degrees: convert them to radians, e.g. with numpy.radians"

# a facing pair and a third person, in metres and radians
XY = np.array([[1.0, 1.0], [2.4, 1.0], [1.7, 2.2]])
YAW = np.array([0.0, np.pi, -np.pi / 2])


# ------------------------------------------------------------------------------------ ids


def test_ids_accept_integers_and_whole_floats():
    for ids in ([3, 7, 11], np.array([3, 7, 11], dtype=np.int32), np.array([3, 7, 11], dtype=np.uint8),
                [3.0, 7.0, 11.0], np.array([3.0, 7.0, 11.0]), ["3", "7", " 11"], [3, 7, "11"],
                np.array([3, 7.0, 11], dtype=object)):
        got = check_ids(ids, 3)
        assert got.dtype == np.int64 and got.tolist() == [3, 7, 11], ids
    assert check_ids([]).shape == (0,) and check_ids(np.zeros((0, 1))).dtype == np.int64
    assert check_ids([-1, 0, 2**40]).tolist() == [-1, 0, 2**40]


@pytest.mark.parametrize("ids,match", [
    ([1.7, 1.2, 3], r"person ids must be integers \(whole numbers\), got \[1.7, 1.2\]"),
    ([1.0, np.nan, 3.0], r"must be integers \(whole numbers\), got \[nan\]"),
    ([1.0, np.inf], r"got \[inf\]"),
    ([1e19, 2.0], r"got \[1e\+19\]"),
    (["1", "x2", "3.5"], r"person ids must be integers, got \['x2', '3.5'\]"),
    ([1, None], r"must be integers, got \[None\]"),
    ([True, False], "got booleans"),
    ([[1, 2], [3, 4]], r"shape \(P,\).*\(2, 2\)"),
    ([1, 2, 1, 3, 3, 3], r"duplicate person ids \[1, 3\]"),
    ([2.0, 2.0], r"duplicate person ids \[2\]"),
])
def test_ids_refused_with_the_offending_values(ids, match):
    with pytest.raises(ValueError, match=match):
        check_ids(ids)


def test_ids_count_must_match_the_people():
    with pytest.raises(ValueError, match="2 ids for 3 people"):
        check_ids([1, 2], 3)


def test_frame_refuses_bad_ids_naming_its_timestamp():
    # used to be silently truncated to ids [1, 1, 3]
    with pytest.raises(ValueError, match=r"^frame 0: person ids must be integers \(whole numbers\), got \[1.7, 1.2\]"):
        Frame(timestamp=0, ids=[1.7, 1.2, 3], xy=XY, yaw=YAW)
    with pytest.raises(ValueError, match=r"^frame 12.5: duplicate person ids \[1\]"):
        Frame(timestamp=12.5, ids=[1, 1, 3], xy=XY, yaw=YAW)
    with pytest.raises(ValueError, match=r"^frame '00:01:02': person ids must be integers, got \['A'\]"):
        Frame(timestamp="00:01:02", ids=["A", "2", "3"], xy=XY, yaw=YAW)
    with pytest.raises(ValueError, match=r"^frame 4: 2 ids for 3 people"):
        Frame(timestamp=4, ids=[1, 2], xy=XY, yaw=YAW)
    f = Frame(timestamp=1, ids=[3.0, 7.0, 11.0], xy=XY, yaw=YAW)  # as the .mat loaders give them
    assert f.ids.dtype == np.int64 and f.ids.tolist() == [3, 7, 11]
    # replace() goes through the same check
    with pytest.raises(ValueError, match="frame 1: duplicate person ids"):
        f.replace(ids=[3, 3, 11])


def test_loaders_name_the_file_and_frame_for_bad_ids(tmp_path, synthetic):
    frames = list(synthetic.frames)
    bad = dataclasses.replace(frames[1], ids=np.array([3, 7, 7, 12, 20, 21, 35]))
    d = write_gcff(tmp_path / "dup", [frames[0], bad])
    with pytest.raises(DatasetError, match=r"features.mat: frame 2 \(timestamp 102\S*\): duplicate person ids \[7\]"):
        load_dataset(d)
    frac = dataclasses.replace(frames[1], ids=np.array([3, 7.5, 11, 12, 20, 21, 35]))
    d = write_gcff(tmp_path / "frac", [frames[0], frac])
    with pytest.raises(DatasetError, match=r"features.mat: frame 2 \(timestamp 102\S*\): person ids must be "
                                           r"integers \(whole numbers\), got \[7.5\]"):
        load_dataset(d)
    d = write_dsutils(tmp_path / "txt", [frames[0], bad])
    with pytest.raises(DatasetError, match=r"features.txt: line 2: duplicate person ids \[7\]"):
        load_dataset(d)


# ---------------------------------------------------------------------------------- units


def test_metres_and_radians_raise_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_positions(XY, YAW)
        check_positions(XY * 5, YAW + 2 * np.pi)      # 7 m apart; radians a turn off, not whole numbers
        check_positions(XY, [0.0, 1.0, 3.0])          # whole numbers, but all within 2 pi
        check_positions([[0.0, 0.0], [9.0, 0.0]], [0, 0])    # two people 9 m apart: under 25 m
        check_positions([[0.0, 0.0], [20.0, 0.0]], [0, np.pi])  # or 20 m, in a hall: metres, alone
        check_positions([[5000.0, 3000.0]], [0.0])    # one person: no neighbour to judge by
        check_positions([], [])
        Frame(timestamp=0, ids=[1, 2, 3], xy=XY, yaw=YAW + [2 * np.pi, -2 * np.pi, 4 * np.pi])
    assert units_problems(XY, YAW) == {}


def test_the_heuristics_thresholds():
    # the median over people of the distance to the nearest neighbour, against 25 m
    assert units_problems(XY * 100, YAW).keys() == {"centimetres"}
    just_over = np.array([[0.0, 0.0], [CM_SUSPECT_M * 1.01, 0.0]])
    assert "centimetres" in units_problems(just_over, [0, 0])
    assert not units_problems(just_over / 1.02, [0, 0])
    # one person far from a tight group is not enough: the median is the group's
    crowd = np.vstack([XY, [[500.0, 500.0]]])
    assert not units_problems(crowd, np.zeros(4))
    # degrees: a value over 2 pi + 0.01 and every value whole
    assert units_problems(XY, [0, 90, 180]).keys() == {"degrees"}
    assert units_problems(XY, [0, 0, 7]).keys() == {"degrees"}
    assert not units_problems(XY, [0, 0, 6])            # 6 < 2 pi
    # fractional degrees, as trackers write them: 90 % of the values over 2 pi and one over 45
    assert units_problems(XY, [10.5, 90.25, 180.7]).keys() == {"degrees"}
    assert "3 of 3 orientations" in units_problems(XY, [10.5, 90.25, 180.7])["degrees"]
    assert units_problems(np.zeros((1, 2)), [123.4]).keys() == {"degrees"}   # one person too
    assert not units_problems(XY, [0.5, 90.25, 180.7])  # one of three within a turn: unwrapped radians?
    assert not units_problems(XY, [7.5, 20.5, 44.5])    # fractional, all under 45
    ten = np.arange(10.0)[:, None] * [1.0, 0.0]
    assert units_problems(ten, [2.5] + [100.5] * 9)     # 9 of 10 over 2 pi is enough
    assert not units_problems(ten, [2.5, 3.5] + [100.5] * 8)
    # a crowd large enough for the k-d tree path gives the same answer as the dense one
    grid = np.stack(np.meshgrid(np.arange(30.0), np.arange(20.0)), -1).reshape(-1, 2)   # 600 people 1 m apart
    assert not units_problems(grid, np.zeros(600)) and units_problems(grid * 100, np.zeros(600))
    both = units_problems(XY * 100, [0, 90, 180])
    assert both.keys() == {"centimetres", "degrees"}
    assert both["centimetres"].startswith(UNIT_FIXES["centimetres"]) and "over 25 m" in both["centimetres"]
    assert both["degrees"].startswith(UNIT_FIXES["degrees"]) and "180" in both["degrees"]


def test_check_positions_warns_naming_the_fix():
    with pytest.warns(UnitsWarning, match=CM) as rec:
        xy, _ = check_positions(XY * 100, YAW)
    assert len(rec) == 1 and "expected metres" in str(rec[0].message)
    assert np.array_equal(xy, XY * 100)  # a warning, not a change
    with pytest.warns(UnitsWarning, match=DEG):
        check_positions(XY, np.degrees(YAW).round())
    with pytest.warns(UnitsWarning, match=rf"^somewhere: {CM}"):
        check_positions(XY * 100, YAW, where="somewhere")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_positions(XY * 100, YAW, check_units=False)
    assert issubclass(UnitsWarning, UserWarning)


def test_frame_checks_the_raw_orientations_before_wrapping():
    deg = [0.0, 180.0, 270.0]
    # wrapped to (-pi, pi], 270 (radians) is no longer a whole number: the check must see 270
    with pytest.warns(UnitsWarning, match=rf"^frame 12.5: {DEG}"):
        f = Frame(timestamp=12.5, ids=[1, 2, 3], xy=XY, yaw=deg)
    assert np.all(np.abs(f.yaw) <= np.pi)
    assert not units_problems(f.xy, f.yaw)
    with pytest.warns(UnitsWarning, match=rf"^frame 3: {CM}"):
        Frame(timestamp=3, ids=[1, 2, 3], xy=XY * 100, yaw=YAW)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Frame(timestamp=3, ids=[1, 2, 3], xy=XY * 100, yaw=deg, check_units=False)


def test_replace_checks_units_unless_told_the_change_keeps_them():
    f = Frame(timestamp=3, ids=[1, 2, 3], xy=XY, yaw=YAW)
    with pytest.warns(UnitsWarning, match=rf"^frame 3: {CM}"):
        f.replace(xy=XY * 100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        moved = f.replace(xy=XY * 100, check_units=False)   # a shift or a flip: units already checked
    assert np.array_equal(moved.xy, XY * 100) and moved.ids.tolist() == [1, 2, 3]


def test_a_scene_centred_detector_checks_units_once_a_frame():
    # predict checks at the boundary; moving the frame onto the detector's grid must not
    # check (and warn) again
    import ospace_lib

    det = ospace_lib.pretrained("anyroom")
    assert det.scene_centred
    with pytest.warns(UnitsWarning) as rec:
        det.predict(XY, np.degrees(YAW).round())
    assert [w.category for w in rec] == [UnitsWarning]


def test_every_detector_warns_through_the_same_check():
    xy_cm, yaw_deg = XY * 100, np.degrees(YAW).round()
    gcff = GCFF(stride=0.7, mdl=3.0)
    with pytest.warns(UnitsWarning, match=CM):
        gcff_labels(gcff, xy_cm, YAW)
    with pytest.warns(UnitsWarning, match=DEG):
        gcff_labels(gcff, XY, yaw_deg)
    det = pretrained_detector()
    with pytest.warns(UnitsWarning, match=CM):
        detect_groups(det, xy_cm, YAW)
    with pytest.warns(UnitsWarning, match=DEG):
        detect_groups(det, XY, yaw_deg)


def test_loaders_warn_once_a_file(tmp_path, synthetic):
    frames = synthetic.frames
    in_cm = [dataclasses.replace(f, xy=f.xy * 100) for f in frames]   # DS_utils text must be metres
    d = write_dsutils(tmp_path / "cm", in_cm)
    with pytest.warns(UnitsWarning) as rec:
        ds = load_dataset(d, annotated_only=False)
    msgs = [str(w.message) for w in rec if issubclass(w.category, UnitsWarning)]
    assert len(msgs) == 1, msgs
    assert msgs[0] == f"{d / 'features.txt'}: {CM} (6 of 6 frames look so, the first line 1)"
    assert len(ds) == 6  # loaded as given: a warning, not an error

    in_deg = [dataclasses.replace(f, yaw_raw=np.degrees(f.yaw).round()) for f in frames]
    d = write_gcff(tmp_path / "deg", in_deg)
    with pytest.warns(UnitsWarning) as rec:
        load_dataset(d)
    msgs = [str(w.message) for w in rec if issubclass(w.category, UnitsWarning)]
    assert len(msgs) == 1 and msgs[0].startswith(f"{d / 'features.mat'}: {DEG} (")
    assert "of 5 frames look so, the first frame 1 (timestamp 101" in msgs[0]


# ---------------------------------------------------------------------- the real datasets

REAL = [("CocktailParty", True, 320), ("CocktailParty", False, None), ("CoffeeBreak/Seq1", True, 45),
        ("CoffeeBreak/Seq2", True, 74), ("SALSA", True, 1143)]


@pytest.mark.parametrize("name,annotated_only,n_frames", REAL,
                         ids=[f"{n}-{'annotated' if a else 'all'}" for n, a, _ in REAL])
def test_no_frame_of_the_real_datasets_looks_like_the_wrong_unit(name, annotated_only, n_frames):
    """The notebooks run under strict nbval: a stray UnitsWarning would fail them.

    The loaders check every frame's raw numbers (orientations before wrapping); the
    detectors check the loaded frames again."""
    require_dataset(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        ds = load_dataset(name, annotated_only=annotated_only)
        for f in ds:
            check_positions(f.xy, f.yaw)
    if n_frames is not None:
        assert len(ds) == n_frames
    else:
        assert len(ds) > 20000  # Cocktail Party: every tracked frame, not only the annotated ones
    assert not [f.timestamp for f in ds if units_problems(f.xy, f.yaw)]


def test_positions_beyond_any_room_are_refused():
    """1e300 m is finite, but its square is not: refused at the boundary, not deep in the features."""
    import ospace_lib

    det = ospace_lib.pretrained("affinity")
    with pytest.raises(ValueError, match="must lie within 1e\\+06 of 0"):
        det.predict([[0, 0], [1.2, 0], [1e300, 5]], [0, 3.1, 1])


def test_a_files_units_warning_comes_once_not_again_per_frame(tmp_path):
    """A recording in centimetres: its loader warns once for the file; the detectors do not
    warn again for each of its frames (a Frame's units were checked when it was built), but
    do for arrays that never were."""
    from types import SimpleNamespace

    import ospace_lib

    d = tmp_path / "cm"
    d.mkdir()
    (d / "features.txt").write_text("".join(f"{t} ID_1 0 0 0 ID_2 120 0 3.14 ID_3 500 500 1.0 ID_4 580 500 -2.0\n"
                                            for t in range(1, 6)))
    with pytest.warns(UnitsWarning) as caught:
        ds = load_dataset(d, annotated_only=False)
    assert len(caught) == 1 and "features.txt: positions look like centimetres" in str(caught[0].message)
    for det in (ospace_lib.pretrained("affinity"), GCFF(stride=0.7, mdl=3.0)):
        with warnings.catch_warnings():
            warnings.simplefilter("error", UnitsWarning)
            assert len(det.predict_frames(ds)) == 5
        bare = SimpleNamespace(ids=ds[0].ids, xy=ds[0].xy, yaw=ds[0].yaw)
        with pytest.warns(UnitsWarning, match="centimetres"):
            det.predict_frames([bare])


def test_booleans_complex_numbers_and_masked_values_are_not_positions():
    with pytest.raises(ValueError, match="positions must be real numbers, got a bool array"):
        check_positions(np.ones((3, 2), bool), YAW)
    with pytest.raises(ValueError, match="orientations must be real numbers, got a complex128 array"):
        check_positions(XY, YAW + 1j)
    # the same as lists, as a robot's code might build them
    with pytest.raises(ValueError, match="positions must be real numbers, got a list of bools"):
        check_positions(np.ones((3, 2), bool).tolist(), YAW)
    with pytest.raises(ValueError, match="orientations must be real numbers, got a list of complex numbers"):
        check_positions(XY, list(YAW + 1j))
    masked = np.ma.masked_array(XY, mask=[[0, 0], [0, 1], [0, 0]])
    with pytest.raises(ValueError, match="masked array with masked values"):
        check_positions(masked, YAW)
    assert np.array_equal(check_positions(np.ma.masked_array(XY), YAW)[0], XY)    # nothing masked: fine


def test_a_frames_groups_are_checked_as_the_loaders_check_them():
    """A person in two groups, or an id that is no whole number, is refused with the frame
    named: tuning on such groups would score a truth that cannot be."""
    from ospace_lib.datasets import Frame
    from ospace_lib.validation import check_groups

    xy, yaw = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), np.zeros(3)
    f = Frame(timestamp=5, ids=[1, 2, 3], xy=xy, yaw=yaw, groups=[[1, 2.0], np.array([3])])
    assert f.groups == ((1, 2), (3,)) and all(type(m) is int for g in f.groups for m in g)
    assert Frame(timestamp=5, ids=[1, 2, 3], xy=xy, yaw=yaw, groups=((1, 9),)).groups == ((1, 9),)  # a lost member
    for groups, message in ((((1, 2), (2, 3)), r"person 2 is in two groups, \(1, 2\) and \(2, 3\)"),
                            (((1,), (1, 2)), "person 1 is in two groups"),
                            ((("a", "b"),), "whole numbers, got 'a'"), (((1.5, 2),), r"whole numbers, got 1.5"),
                            (([True, 2],), "whole numbers, got True"), (((1, 1),), "lists a person twice"),
                            ((3,), "each group must be a sequence"),
                            ("ab", "groups must be a sequence")):
        with pytest.raises(ValueError, match=r"^frame 5: .*" + message):
            Frame(timestamp=5, ids=[1, 2, 3], xy=xy, yaw=yaw, groups=groups)
    assert check_groups([]) == () and check_groups([(1, 2), ()]) == ((1, 2),)   # an empty .mat row: nobody


def test_an_output_file_is_all_or_nothing_and_writes_through_a_link(tmp_path):
    from ospace_lib.validation import OutputError, output_file

    out = tmp_path / "p.jsonl"
    out.write_text("EARLIER\n")
    with pytest.raises(RuntimeError):
        with output_file(out) as fh:
            fh.write("half\n")
            raise RuntimeError("the run fails")
    assert out.read_text() == "EARLIER\n" and sorted(p.name for p in tmp_path.iterdir()) == ["p.jsonl"]
    link = tmp_path / "link.jsonl"
    link.symlink_to(out)
    with output_file(link) as fh:
        fh.write("new\n")
    assert link.is_symlink() and out.read_text() == "new\n"
    with pytest.raises(OutputError, match=rf"^{tmp_path / 'no' / 'p.jsonl'}: cannot write it"):
        with output_file(tmp_path / "no" / "p.jsonl") as fh:
            pass
