"""Duplicate tracks: one person tracked twice is one person, for a detector and for the tracker."""

import doctest

import numpy as np
import pytest

import ospace_lib
from ospace_lib import duplicates
from ospace_lib.baselines.gcff import GCFF
from ospace_lib.cli import main
from ospace_lib.datasets import Frame
from ospace_lib.duplicates import duplicate_of, predict_without_duplicates
from ospace_lib.tracking import GroupTracker
from ospace_lib.validation import ParameterError

from conftest import pretrained_detector

#: a copy this far from its person: a tracker's second track of one body
OFFSET = 0.03


def test_the_docstrings_examples_hold():
    result = doctest.testmod(duplicates, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 3 and result.failed == 0


def test_a_chain_is_one_person_kept_under_its_first_track():
    # 0-1 and 1-2 are 8 cm apart (0-2 16 cm), orientations across the +-pi seam
    xy = [[5.0, 5.0], [0.0, 0.0], [0.08, 0.0], [0.16, 0.0], [0.0, 0.05]]
    yaw = [0.0, 3.1, -3.1, 3.05, 0.0]          # the last: 5 cm away, but facing the other way
    assert duplicate_of(xy, yaw).tolist() == [0, 1, 1, 1, 4]
    assert duplicate_of(xy, yaw, within=0.05).tolist() == [0, 1, 2, 3, 4]
    assert duplicate_of(xy, yaw, facing=np.pi).tolist() == [0, 1, 1, 1, 1]
    assert duplicate_of(np.zeros((0, 2)), np.zeros(0)).tolist() == []


@pytest.mark.parametrize("kw, name", [({"within": 0}, "within"), ({"within": -0.1}, "within"),
                                      ({"within": np.nan}, "within"), ({"within": np.inf}, "within"),
                                      ({"within": True}, "within"), ({"within": "0.1"}, "within"),
                                      ({"facing": 0}, "facing"), ({"facing": 4.0}, "facing")])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ParameterError, match=f"^{name} must be"):
        duplicate_of([[0, 0]], [0.0], **kw)
    with pytest.raises(ParameterError, match=f"^{name} must be"):
        predict_without_duplicates(GCFF(stride=0.7, mdl=3.0), [[0, 0]], [0.0], **kw)


def test_bad_frames_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        duplicate_of([[0, 0], [np.nan, 1]], [0.0, 0.0])
    with pytest.raises(ValueError):
        duplicate_of([[0, 0], [1, 1]], [0.0])


@pytest.mark.parametrize("name", ["CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"])
def test_no_annotated_person_is_anyone_elses_duplicate(load_named, name):
    for f in load_named(name).frames:
        assert np.array_equal(duplicate_of(f.xy, f.yaw), np.arange(len(f.xy))), f"frame {f.timestamp}"


def _copies(frames):
    """Each frame with someone alone, a copy of the first such person appended (OFFSET
    away, facing the same way), and the index of the person copied."""
    out = []
    for f in frames:
        grouped = {m for g in f.groups for m in g if len(g) >= 2}
        alone = [k for k, pid in enumerate(f.ids) if pid not in grouped]
        if alone:
            k = alone[0]
            xy = np.vstack([f.xy, f.xy[k] + [OFFSET, 0.0]])
            out.append((f.xy, f.yaw, xy, np.append(f.yaw, f.yaw[k]), k))
    return out


@pytest.mark.parametrize("which", ["pair detector", "GCFF"])
def test_a_copy_of_someone_alone_makes_no_phantom_pair(cocktail, which):
    det = pretrained_detector() if which == "pair detector" else GCFF.for_dataset(cocktail)
    cases = _copies(cocktail.frames)
    assert len(cases) > 100
    phantom = merged_differs = 0
    for xy0, yaw0, xy, yaw, k in cases:
        P = len(xy)
        phantom += any(sorted(g) == [k, P - 1] for g in det.predict(xy, yaw).groups)
        own = det.predict(xy0, yaw0)
        got = predict_without_duplicates(det, xy, yaw)
        # alone as annotated; the detector may put them in a group, and then their copy too
        merged_differs += got.groups != [g + [P - 1] if k in g else g for g in own.groups]
        assert got.labels[P - 1] == got.labels[k]
        assert got.extras["duplicate_of"].tolist() == list(range(P - 1)) + [k]
        np.testing.assert_array_equal(got.centres, own.centres)
        if "affinity" in own.extras:
            A = got.extras["affinity"]
            assert A.shape == (P, P) and A[k, P - 1] == 1.0
            np.testing.assert_array_equal(A[:-1, :-1], own.extras["affinity"])
            np.testing.assert_array_equal(A[-1, :-1], own.extras["affinity"][k])
    assert phantom > 20              # what the merge is for (75 and 55 of 117 frames when measured)
    assert merged_differs == 0


def test_a_duplicate_of_a_member_is_in_the_members_group(cocktail):
    f = next(f for f in cocktail.frames if any(len(g) >= 3 for g in f.groups))
    det = pretrained_detector()
    own = det.predict(f.xy, f.yaw)
    k = next(g[0] for g in own.groups if len(g) >= 3)
    got = predict_without_duplicates(det, np.vstack([f.xy, f.xy[k] + [0, OFFSET]]), np.append(f.yaw, f.yaw[k]))
    assert got.groups == [g + [len(f.xy)] if k in g else g for g in own.groups]


def _with_copy(frames):
    """The frames with a copy of each frame's lowest id (OFFSET away, under id 10**6 +
    that id, so the original is the one kept), and the copy's id per frame."""
    out, copy_ids = [], []
    for f in frames:
        k = int(np.argmin(f.ids))
        out.append(Frame(timestamp=f.timestamp, ids=list(f.ids) + [10**6 + int(f.ids[k])],
                         xy=np.vstack([f.xy, f.xy[k] + [OFFSET, 0.0]]), yaw=np.append(f.yaw, f.yaw[k])))
        copy_ids.append(10**6 + int(f.ids[k]))
    return out, copy_ids


@pytest.mark.parametrize("how", [{}, {"margin": 0.1}, {"calibrate": True}, {"gcff": True}])
def test_the_tracker_tracks_a_person_tracked_twice_once(cocktail, how):
    how = dict(how)
    det = GCFF.for_dataset(cocktail) if how.pop("gcff", False) else pretrained_detector()
    frames = cocktail.frames[:60]
    doubled, copy_ids = _with_copy(frames)
    plain = list(GroupTracker(det, **how).run(frames))
    merged = list(GroupTracker(det, merge_within=0.1, **how).run(doubled))
    unmerged = list(GroupTracker(det, **how).run(doubled))
    in_group = 0
    for a, b, c in zip(plain, merged, copy_ids):
        # the same groups (their ids can differ: the copy counts in how groups overlap)
        without = sorted(tuple(m for m in g.members if m != c) for g in b.groups)
        assert without == sorted(a.member_groups), f"frame {a.timestamp}"
        orig = c - 10**6
        assert [c in g.members for g in b.groups] == [orig in g.members for g in b.groups]
        in_group += any(c in g.members for g in b.groups)
    assert 0 < in_group < len(frames)        # copies of people in groups and of people alone
    assert [fr.member_groups for fr in unmerged] != [fr.member_groups for fr in merged]


def test_the_tracker_refuses_a_bad_merge_distance():
    with pytest.raises(ParameterError, match="^merge_within must be"):
        GroupTracker(GCFF(stride=0.7, mdl=3.0), merge_within=0)


def test_the_cli_merges_duplicates(synthetic, tmp_path, capsys):
    import json

    from ospace_lib.datasets import load_dataset
    from ospace_lib.tracking import track_records

    out = tmp_path / "merged.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--method", "gcff",
                 "--merge-within", "0.1", "--annotated-only"]) == 0
    ds = load_dataset(synthetic.gcff)
    want = track_records(GCFF.for_dataset(ds), ds.frames, merge_within=0.1)
    assert [json.loads(x) for x in out.read_text().splitlines()] == json.loads(json.dumps(want))
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--merge-within", "-1"]) == 2
    assert "error: --merge-within must be a positive finite number of metres, got -1.0" in capsys.readouterr().err


def test_the_cut_for_T_goes_to_the_detector():
    # predict_without_duplicates takes any Detector, the pair detector's T included
    det = ospace_lib.pretrained()
    xy, yaw = [[0, 0], [0.7, 0], [0.72, 0.0]], [0.0, np.pi, np.pi]
    for T in (2 / 3, 1):
        got = predict_without_duplicates(det, xy, yaw, T=T)
        assert got.groups == [[0, 1, 2]]
        assert got.groups == [g + [2] if 1 in g else g for g in det.predict(xy[:2], yaw[:2], T=T).groups]


def test_a_detector_is_needed():
    with pytest.raises(ParameterError, match="^detector must be a Detector, got list"):
        predict_without_duplicates([], [[0, 0]], [0.0])
