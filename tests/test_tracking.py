"""GroupTracker: ids that persist, events, causal smoothing, and the ``track`` command."""

import json

import numpy as np
import pytest

from ospace_lib.baselines.gcff import GCFF
from ospace_lib.cli import main
from ospace_lib.datasets import Frame
from ospace_lib.tracking import GroupTracker, InputAverage, id_switches

#: GCFF with the synthetic scenes' setting: a group on a 0.7 m circle facing its centre
MODEL = GCFF(stride=0.7, mdl=3.0)


def _circle(centre, n, r=0.7, start=0.0):
    a = start + 2 * np.pi * np.arange(n) / n
    xy = np.asarray(centre) + r * np.c_[np.cos(a), np.sin(a)]
    return xy, a + np.pi


def _frame(t, parts, alone=()):
    """A frame of groups ``parts``: [(ids, centre), ...], plus people alone far away."""
    ids, xy, yaw = [], [], []
    for members, centre in parts:
        p, y = _circle(centre, len(members))
        ids += list(members)
        xy.append(p)
        yaw.append(y)
    for k, pid in enumerate(alone):
        ids.append(pid)
        xy.append(np.array([[30.0 + 6 * k, 30.0]]))
        yaw.append(np.array([0.3]))
    return Frame(timestamp=t, ids=ids, xy=np.vstack(xy), yaw=np.concatenate(yaw))


def _story():
    """Two groups; person 5 joins group A at t=2 and leaves at t=4; group B dissolves at t=5."""
    A, B = (0.0, 0.0), (8.0, 0.0)
    return [
        _frame(0, [((1, 2, 3), A), ((7, 8), B)], alone=(5,)),
        _frame(1, [((1, 2, 3), A), ((7, 8), B)], alone=(5,)),
        _frame(2, [((1, 2, 3, 5), A), ((7, 8), B)]),
        _frame(3, [((1, 2, 3, 5), A), ((7, 8), B)]),
        _frame(4, [((1, 2, 3), A), ((7, 8), B)], alone=(5,)),
        _frame(5, [((1, 2, 3), A)], alone=(5, 7, 8)),
    ]


def test_ids_persist_through_a_join_and_a_leave():
    out = GroupTracker(MODEL).run(_story())
    assert [fr.member_groups for fr in out][:3] == [[(1, 2, 3), (7, 8)], [(1, 2, 3), (7, 8)],
                                                    [(1, 2, 3, 5), (7, 8)]]
    ida = {fr.groups[0].id for fr in out}
    assert len(ida) == 1                                   # group A keeps its id throughout
    idb = out[0].groups[1].id
    assert all(fr.groups[1].id == idb for fr in out[:5]) and idb not in ida


def test_events_are_emitted():
    out = GroupTracker(MODEL).run(_story())
    a, b = out[0].groups[0].id, out[0].groups[1].id
    ev = [[(e["type"], e["group"], e.get("person")) for e in fr.events] for fr in out]
    assert sorted(ev[0]) == sorted([("formed", a, None), ("formed", b, None)])
    assert ev[1] == []
    assert ev[2] == [("joined", a, 5)]
    assert ev[4] == [("left", a, 5)]
    assert ev[5] == [("dissolved", b, None)]
    assert out[0].events[0]["members"] in ([1, 2, 3], [7, 8])


def test_a_one_frame_flicker_is_suppressed_by_smoothing():
    A = (0.0, 0.0)
    together = [_frame(t, [((1, 2, 3), A)]) for t in range(4)]
    # t=4: the detector sees the group broken (members scattered), for one frame only
    broken = Frame(timestamp=4, ids=[1, 2, 3], xy=[[0, 0], [9, 0], [0, 9]], yaw=[0.0, 1.0, 2.0])
    frames = together + [broken] + [_frame(t, [((1, 2, 3), A)]) for t in range(5, 9)]
    raw = GroupTracker(MODEL).run(frames)
    assert raw[4].groups == [] and raw[5].groups[0].id != raw[3].groups[0].id   # the id is lost
    assert id_switches(raw) == 1
    smooth = GroupTracker(MODEL, smooth=5).run(frames)
    assert [fr.member_groups for fr in smooth[:2]] == [[], []]             # formed once 3 of 5 frames say so
    assert all(fr.member_groups == [(1, 2, 3)] for fr in smooth[2:])          # then never split
    assert len({fr.groups[0].id for fr in smooth[2:]}) == 1 and id_switches(smooth) == 0
    assert all(e["type"] == "formed" for fr in smooth for e in fr.events)
    # a lasting change does go through, a majority of the window later
    apart = together + [Frame(timestamp=t, ids=[1, 2, 3], xy=[[0, 0], [9, 0], [0, 9]], yaw=[0.0, 1.0, 2.0])
                        for t in range(4, 10)]
    late = GroupTracker(MODEL, smooth=5).run(apart)
    assert late[5].groups and late[-1].groups == []
    assert any(e["type"] == "dissolved" for fr in late for e in fr.events)


def _flicker_frames(gone=1, after=4):
    """Group (1, 2, 3) together, broken for ``gone`` frames, together again."""
    A = (0.0, 0.0)
    broken = [Frame(timestamp=4 + t, ids=[1, 2, 3], xy=[[0, 0], [9, 0], [0, 9]], yaw=[0.0, 1.0, 2.0])
              for t in range(gone)]
    return ([_frame(t, [((1, 2, 3), A)]) for t in range(4)] + broken
            + [_frame(4 + gone + t, [((1, 2, 3), A)]) for t in range(after)])


def test_memory_gives_a_returning_group_its_id_back_without_touching_the_groups():
    frames = _flicker_frames(gone=2)
    raw = GroupTracker(MODEL).run(frames)
    kept = GroupTracker(MODEL, memory=2).run(frames)
    assert [fr.member_groups for fr in kept] == [fr.member_groups for fr in raw]   # the detector's groups
    assert kept[4].groups == [] and kept[5].groups == []
    assert len({g.id for fr in kept for g in fr.groups}) == 1 and id_switches(kept) == 0
    assert id_switches(raw) == 1
    types = [e["type"] for fr in kept for e in fr.events]
    assert types == ["formed"]                       # neither dissolved nor formed again
    # missing longer than the memory: dissolved once the memory runs out, then a new id
    late = GroupTracker(MODEL, memory=2).run(_flicker_frames(gone=3))
    ev = [[e["type"] for e in fr.events] for fr in late]
    assert ev[4] == [] and ev[5] == [] and ev[6] == ["dissolved"] and ev[7] == ["formed"]
    assert late[7].groups[0].id != late[0].groups[0].id


def test_observe_tracks_groups_from_elsewhere_and_checks_them():
    tr = GroupTracker(MODEL, memory=1)
    a = tr.observe(0, [1, 2, 3, 4], [(2, 1), (3, 4)])
    assert a.member_groups == [(1, 2), (3, 4)]
    b = tr.observe(1, [1, 2, 3, 4, 5], [(1, 2, 5), (3, 4)])
    assert [g.id for g in b.groups] == [g.id for g in a.groups]
    assert b.events == [{"type": "joined", "group": a.groups[0].id, "person": 5}]
    with pytest.raises(ValueError, match="frame 2.*not in the frame"):
        tr.observe(2, [1, 2], [(1, 9)])
    with pytest.raises(ValueError, match="memory"):
        GroupTracker(MODEL, memory=-1)


def _record(t, ids):
    """A robot's own record of a frame (not a Frame): three people in a group."""
    from types import SimpleNamespace

    xy, yaw = _circle((0.0, 0.0), 3)
    return SimpleNamespace(timestamp=t, ids=ids, xy=xy, yaw=yaw)


def test_timestamps_spelled_as_strings_are_ordered_as_numbers():
    """Files write timestamps as text: "10" then "9" is out of order; a label that is not a
    number cannot be ordered, and neither breaks the order of the numeric ones around it."""
    for memory in (0, 3):
        tr = GroupTracker(MODEL, memory=memory)
        tr.update(_record("10", [1, 2, 3]))
        with pytest.raises(ValueError, match=r"frame '9': not after the last frame tracked \('10'\)"):
            tr.update(_record("9", [1, 2, 3]))
        tr.update(_record(np.int64(11), [1, 2, 3]))
        tr.update(_record("camera A", [1, 2, 3]))
        with pytest.raises(ValueError, match=r"frame 10.5: not after the last frame tracked \(np.int64\(11\)\)"):
            tr.update(_record(10.5, [1, 2, 3]))
        with pytest.raises(ValueError, match="frame 'nan': the timestamp is not a finite number"):
            tr.update(_record("nan", [1, 2, 3]))
        assert tr.update(_record("12", [1, 2, 3])).groups[0].members == (1, 2, 3)


def test_dates_times_and_time_spans_are_ordered_too():
    """A robot stamps frames with datetimes or numpy datetime64 (or times since start): a
    frame not after the last is refused as a numeric one is; kinds are not mixed; a bool or
    a not-a-time is no timestamp."""
    import datetime as dt

    t0 = np.datetime64("2026-12-24T10:00:00")
    stamps = {"datetime64": [t0, t0 + np.timedelta64(200, "ms")],
              "datetime": [dt.datetime(2026, 12, 24, 10), dt.datetime(2026, 12, 24, 10, 0, 1)],
              "mixed date kinds": [dt.datetime(2026, 12, 24, 10), t0 + np.timedelta64(1, "s")],
              "timedelta": [np.timedelta64(5, "s"), dt.timedelta(seconds=6)],
              "time of day": [dt.time(9, 59), dt.time(10, 0)]}
    for kind, (a, b) in stamps.items():
        tr = GroupTracker(MODEL)
        tr.update(_record(a, [1, 2, 3]))
        tr.update(_record(b, [1, 2, 3]))
        with pytest.raises(ValueError, match=r"not after the last frame tracked"):
            tr.update(_record(a, [1, 2, 3]))
        tr.update(_record("a label", [1, 2, 3]))        # cannot be ordered: taken as given
        with pytest.raises(ValueError, match=r"not after the last frame tracked"):
            tr.update(_record(b, [1, 2, 3]))
    tr = GroupTracker(MODEL)
    tr.update(_record(12.0, [1, 2, 3]))
    with pytest.raises(ValueError, match=r"its timestamp is a date and time, the last frame tracked's \(12.0\) a number"):
        tr.update(_record(t0, [1, 2, 3]))
    with pytest.raises(ValueError, match=r"frame True: a bool is not a timestamp"):
        tr.update(_record(True, [1, 2, 3]))
    with pytest.raises(ValueError, match=r"the timestamp is not a time \(NaT\)"):
        GroupTracker(MODEL).update(_record(np.datetime64("NaT"), [1, 2, 3]))
    aware = GroupTracker(MODEL)
    aware.update(_record(dt.datetime(2026, 12, 24, 10, tzinfo=dt.timezone.utc), [1, 2, 3]))
    with pytest.raises(ValueError, match=r"cannot be ordered after the last frame tracked"):
        aware.update(_record(dt.datetime(2026, 12, 24, 11), [1, 2, 3]))


def test_a_tracker_refuses_frames_it_cannot_take():
    """Frames out of time order or twice, a person in two groups, repeated ids, a NaN
    timestamp, something that is not a frame, an unknown T: each a ValueError naming the
    frame, and the tracker's state is as before (the next good frame tracks on)."""
    tr = GroupTracker(MODEL)
    first = tr.observe(10, [1, 2, 3], [(1, 2)])
    bad = [(lambda: tr.observe(10, [1, 2, 3], [(1, 2)]), r"frame 10: not after the last frame tracked \(10\)"),
           (lambda: tr.observe(9, [1, 2, 3], [(1, 2)]), "frame 9: not after"),
           (lambda: tr.observe(11, [1, 2, 3], [(1, 2), (2, 3)]), r"frame 11: person\(s\) \[2\] in more than one group"),
           (lambda: tr.observe(11, [1, 1, 3], [(1, 3)]), "frame 11: .*duplicate"),
           (lambda: tr.observe(float("nan"), [1, 2], [(1, 2)]), "frame nan: the timestamp is not a finite number"),
           (lambda: tr.update(None), "update takes a frame with ids, xy and yaw"),
           (lambda: tr.update((1, 2)), "update takes a frame"),
           (lambda: tr.update(_record(11, [1, 2, 3, 4])), "frame 11: 4 ids for 3 people"),
           (lambda: tr.update(_record(11, [1, 2])), "frame 11: 2 ids for 3 people"),
           (lambda: tr.update(_record("9.5", [1, 2, 3])), r"frame '9.5': not after the last frame tracked \(10\)"),
           (lambda: tr.observe(np.array([9.0]), [1, 2], [(1, 2)]), r"frame array\(\[9\.\]\): a timestamp is one value"),
           (lambda: tr.observe([11, 12], [1, 2], [(1, 2)]), "a timestamp is one value .* not a list"),
           (lambda: tr.observe({"t": 11}, [1, 2], [(1, 2)]), "not a dict"),
           (lambda: GroupTracker(MODEL, T="0.5"), "T must be None, '2/3' or '1'")]
    for call, message in bad:
        with pytest.raises(ValueError, match=message):
            call()
    nxt = tr.observe(11, [1, 2, 3], [(1, 2)])
    assert [g.id for g in nxt.groups] == [g.id for g in first.groups] and nxt.events == []
    rec = first.record()            # a JSON line's content: editing it leaves the frame as it was
    rec["events"][0]["members"].append(99)
    rec["events"].clear()
    assert first.events and first.record()["events"] == first.events and 99 not in first.events[0]["members"]


def test_causal_output_at_t_does_not_depend_on_later_frames(cocktail):
    frames = cocktail.frames[100:160]
    for smooth, memory in ((0, 0), (5, 0), (0, 15)):
        full = [fr.record() for fr in GroupTracker(MODEL, smooth=smooth, memory=memory).run(frames)]
        for cut in (10, 37):
            part = [fr.record() for fr in GroupTracker(MODEL, smooth=smooth, memory=memory).run(frames[:cut])]
            assert part == full[:cut]
        # and changing the future changes nothing of the past
        later = frames[:20] + [f.replace(xy=f.xy[::-1], yaw=f.yaw[::-1]) for f in frames[20:]]
        assert [fr.record() for fr in
                GroupTracker(MODEL, smooth=smooth, memory=memory).run(later)][:20] == full[:20]


def test_the_order_people_come_in_changes_nothing(load_named):
    """A robot's perception lists people in any order: the tracker hands the detector each
    frame sorted by id, so ids, groups and events are those of the sorted frames, even for
    frames where the detector alone answers otherwise in another order."""
    import ospace_lib

    det = ospace_lib.pretrained()
    frames = load_named("CoffeeBreak/Seq1").frames[:30]
    rng = np.random.default_rng(0)
    shuffled = []
    for f in frames:
        p = rng.permutation(f.n_people)
        shuffled.append(f.replace(ids=f.ids[p], xy=f.xy[p], yaw=f.yaw[p]))
    assert any(sorted(map(sorted, a)) != sorted(map(sorted, b))     # the detector alone does depend on it
               for a, b in zip(det.predict_frames(frames), det.predict_frames(shuffled)))
    for kw in ({}, {"margin": 0.1}, {"average": 3}):
        want = [fr.record() for fr in GroupTracker(det, **kw).run(frames)]
        assert [fr.record() for fr in GroupTracker(det, **kw).run(shuffled)] == want, kw


def test_the_tracker_wraps_any_detector():
    with pytest.raises(ValueError, match="Detector"):
        GroupTracker(object())
    with pytest.raises(ValueError, match="smooth"):
        GroupTracker(MODEL, smooth=-1)
    with pytest.raises(ValueError, match="k must"):
        GroupTracker(MODEL, smooth=3, k=4)
    for bad in (2.5, True, "3"):          # int() had taken 2.5 as 2 without a word
        with pytest.raises(ValueError, match=r"smooth must be an integer >= 0"):
            GroupTracker(MODEL, smooth=bad)
    with pytest.raises(ValueError, match=r"k must be an integer, got 1.5"):
        GroupTracker(MODEL, smooth=3, k=1.5)
    assert GroupTracker(MODEL, smooth=3.0).smooth == 3


def test_the_cli_writes_the_documented_lines(synthetic, tmp_path, capsys):
    out = tmp_path / "track.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--method", "gcff",
                 "--smooth", "3", "--memory", "5"]) == 0
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert [rec["timestamp"] for rec in lines] == [f.timestamp for f in synthetic.frames]
    for rec in lines:
        assert set(rec) == {"timestamp", "groups", "events"}
        for g in rec["groups"]:
            assert set(g) == {"id", "members"} and isinstance(g["id"], int) and len(g["members"]) >= 2
            assert g["members"] == sorted(g["members"])
        for e in rec["events"]:
            assert e["type"] in ("formed", "joined", "left", "dissolved") and isinstance(e["group"], int)
    assert any(rec["groups"] for rec in lines)
    first = next(rec for rec in lines if rec["groups"])
    assert {e["type"] for e in first["events"]} == {"formed"}
    ann = tmp_path / "ann.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(ann), "--annotated-only"]) == 0
    assert len(ann.read_text().splitlines()) == len(synthetic.annotated) < len(lines)
    assert main(["track", "--data", str(tmp_path / "nowhere"), "--out", str(ann)]) == 2
    assert "error" in capsys.readouterr().err


class _Scripted:
    """A pair detector whose probabilities are scripted frame by frame: frame t's
    timestamp indexes ``probs`` (one probability, people 1 and 2), cut 0.5."""

    def __init__(self, probs):
        self.probs = probs

    def predict(self, xy, yaw, T=None):
        from ospace_lib.detection import Detection

        p = self.probs[int(xy[0, 0])]
        A = np.array([[1.0, p], [p, 1.0]])
        part = np.array([0, 0]) if p > 0.5 else np.array([0, 1])
        return Detection.from_partition(part, lambda groups: np.zeros((len(groups), 2)), {"affinity": A})

    def cut(self, T=None):
        return 0.5

    def groups_from_affinity(self, A, T=None):
        return [(0, 1)] if A[0, 1] > 0.5 else []


def _pair_frames(n):
    return [Frame(timestamp=t, ids=[1, 2], xy=np.array([[float(t), 0.0], [float(t) + 1, 0.0]]),
                  yaw=np.array([0.0, np.pi])) for t in range(n)]


def test_the_margin_holds_a_wavering_pair_and_passes_a_sure_change():
    probs = [0.9, 0.45, 0.55, 0.42, 0.2, 0.45, 0.58, 0.62, 0.1]
    det = _Scripted(probs)
    raw = [fr.member_groups for fr in GroupTracker(det).run(_pair_frames(len(probs)))]
    held = [fr.member_groups for fr in GroupTracker(det, margin=0.1).run(_pair_frames(len(probs)))]
    g = [(1, 2)]
    assert raw == [g, [], g, [], [], [], g, g, []]              # the detector flickers at the cut
    # linked at 0.9; 0.45 and 0.42 are within 0.1 of the cut: held; 0.2 is sure: apart at once;
    # 0.58 is within the margin: kept apart; 0.62 is sure: linked; 0.1: apart
    assert held == [g, g, g, g, [], [], [], g, []]
    tracked = GroupTracker(det, margin=0.1).run(_pair_frames(len(probs)))
    assert sum(e["type"] == "formed" for fr in tracked for e in fr.events) == 2  # raw: 3
    # the margin is causal: the first frames' answers do not depend on later frames
    assert [fr.member_groups for fr in GroupTracker(det, margin=0.1).run(_pair_frames(5))] == held[:5]


def test_the_margin_needs_pair_probabilities():
    with pytest.raises(ValueError, match="pair probabilities.*GCFF"):
        GroupTracker(MODEL, margin=0.1)
    for bad in (-0.1, 1.0, True, "0.1"):
        with pytest.raises(ValueError, match="margin"):
            GroupTracker(_Scripted([0.5]), margin=bad)
    assert GroupTracker(_Scripted([0.5]), margin=np.float32(0.1)).margin == pytest.approx(0.1)
    tr = GroupTracker(_Scripted([0.5]), margin=0.1)
    with pytest.raises(ValueError, match="frame 7.*shape"):
        tr.observe_affinity(7, [1, 2, 3], np.eye(2))
    with pytest.raises(ValueError, match="frame 8.*NaN"):
        tr.observe_affinity(8, [1, 2], np.array([[1.0, np.nan], [np.nan, 1.0]]))
    with pytest.raises(ValueError, match=r"frame 8: affinity holds values outside \[0, 1\] \(-3 to 7\)"):
        tr.observe_affinity(8, [1, 2], np.array([[1.0, 7.0], [-3.0, 1.0]]))
    with pytest.raises(ValueError, match="frame 8: affinity is not symmetric .* 0.1"):
        tr.observe_affinity(8, [1, 2], np.array([[1.0, 0.2], [0.3, 1.0]]))
    # ids beyond 32 bits keep their pairs apart
    big = [2 ** 40, 2 ** 40 + 1]
    assert tr.observe_affinity(9, big, np.array([[1, 0.9], [0.9, 1]])).member_groups == [tuple(big)]
    assert tr.observe_affinity(10, big, np.array([[1, 0.45], [0.45, 1]])).member_groups == [tuple(big)]  # held


def test_margin_zero_through_the_affinities_is_the_detector(cocktail):
    """On Cocktail Party's annotated frames, the pair detector's groups recovered from its
    own probabilities are its groups, and a margin changes some frames, not most."""
    import ospace_lib

    det = ospace_lib.pretrained("affinity")
    frames = cocktail.frames[:120]
    plain = GroupTracker(det).run(frames)
    via = GroupTracker(det)
    via_out = [via.observe_affinity(f.timestamp, f.ids, det.predict(f.xy, f.yaw).extras["affinity"]) for f in frames]
    assert [fr.member_groups for fr in via_out] == [fr.member_groups for fr in plain]
    held = GroupTracker(det, margin=0.1).run(frames)
    changed = sum(a.member_groups != b.member_groups for a, b in zip(held, plain))
    assert 0 < changed < len(frames) // 4


def test_the_cli_takes_a_margin(synthetic, tmp_path, capsys):
    out = tmp_path / "held.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--margin", "0.1",
                 "--annotated-only"]) == 0
    assert len(out.read_text().splitlines()) == len(synthetic.annotated)
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--method", "gcff",
                 "--margin", "0.1"]) == 2
    assert "error: --margin needs a detector with pair probabilities" in capsys.readouterr().err


# ------------------------------------------------------------------ averaging the input


def test_the_input_average_is_a_causal_mean_that_forgets():
    avg = InputAverage(2)
    assert [avg.update([1], [[x, 0.0]], [0.0])[0][0, 0] for x in (0.0, 2.0, 4.0)] == [0.0, 1.0, 3.0]
    # orientations average on the circle: across the wrap at pi, not through 0
    avg = InputAverage(2)
    avg.update([1], [[0.0, 0.0]], [np.pi - 0.1])
    _, yaw = avg.update([1], [[0.0, 0.0]], [-np.pi + 0.1])
    assert abs(abs(yaw[0]) - np.pi) < 1e-9
    # a frame someone misses is skipped, not counted as a position; rows follow the ids given
    avg = InputAverage(3)
    avg.update([1, 2], [[0.0, 0.0], [5.0, 5.0]], [0.0, 0.0])
    avg.update([2], [[5.0, 5.0]], [0.0])
    xy, _ = avg.update([2, 1], [[5.0, 5.0], [3.0, 0.0]], [0.0, 0.0])
    assert xy.tolist() == [[5.0, 5.0], [1.5, 0.0]]
    # someone away for the whole window starts afresh
    avg.update([2], [[5.0, 5.0]], [0.0])
    avg.update([2], [[5.0, 5.0]], [0.0])
    avg.update([2], [[5.0, 5.0]], [0.0])
    xy, _ = avg.update([1], [[9.0, 9.0]], [0.0])
    assert xy.tolist() == [[9.0, 9.0]]


def test_the_input_average_refuses_bad_input_by_name():
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="window"):
            InputAverage(bad)
    avg = InputAverage(3)
    with pytest.raises(ValueError, match="frame 12.*finite"):
        avg.update([1, 2], [[0.0, 0.0], [np.nan, 1.0]], [0.0, 0.0], where="frame 12")
    with pytest.raises(ValueError, match="frame 13"):
        avg.update([1, 1], [[0.0, 0.0], [1.0, 1.0]], [0.0, 0.0], where="frame 13")
    with pytest.raises(ValueError, match="average"):
        GroupTracker(MODEL, average=-1)


def test_averaging_keeps_a_group_through_a_one_frame_glitch_of_the_tracker():
    frames = [f for f, _ in zip(_story(), range(2))] * 2   # group A (1, 2, 3) and B (7, 8), four frames
    frames = [f.replace(timestamp=t) for t, f in enumerate(frames)]
    # frame 2: the tracker turns person 8 round, away from 7
    turned = np.asarray(frames[2].ids) == 8
    frames[2] = frames[2].replace(yaw=np.where(turned, frames[2].yaw + np.pi, frames[2].yaw))
    strict = GCFF(stride=0.7, mdl=0.3)   # a label cost that splits two people whose o-spaces part
    plain = GroupTracker(strict).run(frames)
    averaged = GroupTracker(strict, average=3).run(frames)
    assert (7, 8) not in plain[2].member_groups                    # the glitch breaks the pair ...
    assert all((7, 8) in fr.member_groups for fr in averaged)      # ... the average keeps it
    assert [fr.member_groups for fr in GroupTracker(strict, average=1).run(frames)] == \
        [fr.member_groups for fr in plain]


def test_averaging_the_tracks_wins_back_what_tracker_noise_costs(cocktail):
    """Cocktail Party's 15 Hz tracks before each of the paper's test frames, with a fresh
    error of 0.2 m and 30 degrees in every tracked frame (seeded): GCFF on the averaged last
    8 tracked frames is close to its clean F1, on the noisy frame alone far below it."""
    from ospace_lib.datasets import load_dataset, seq_split
    from ospace_lib.metrics import f1_at

    dense = load_dataset("CocktailParty", annotated_only=False).frames
    where = {f.timestamp: k for k, f in enumerate(dense) if f.annotated}
    test = list(cocktail.frames[seq_split(len(cocktail))["test"]])
    rng = np.random.default_rng(0)
    single, averaged = [], []
    for f in test:
        avg = InputAverage(8)
        for k in range(where[f.timestamp] - 7, where[f.timestamp] + 1):
            g = dense[k]
            xy = g.xy + rng.normal(0.0, 0.2, g.xy.shape)
            yaw = g.yaw + rng.normal(0.0, np.radians(30), g.n_people)
            a_xy, a_yaw = avg.update(g.ids, xy, yaw)
        assert np.array_equal(g.ids, f.ids)
        single.append(f.replace(xy=xy, yaw=yaw))
        averaged.append(f.replace(xy=a_xy, yaw=a_yaw))
    truth = [f.groups for f in test]
    score = {name: f1_at(truth, MODEL.predict_frames(fr))   # T = 2/3
             for name, fr in (("clean", test), ("single", single), ("averaged", averaged))}
    assert score["single"] < score["clean"] - 0.05
    assert score["averaged"] > score["single"] + 0.04
    assert score["averaged"] > score["clean"] - 0.03


def test_the_cli_takes_an_average(synthetic, tmp_path, capsys):
    from ospace_lib.datasets import load_dataset
    from ospace_lib.tracking import track_records

    out = tmp_path / "averaged.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--method", "gcff",
                 "--average", "5", "--annotated-only"]) == 0
    ds = load_dataset(synthetic.gcff)
    want = track_records(GCFF.for_dataset(ds), ds.frames, average=5)
    assert [json.loads(x) for x in out.read_text().splitlines()] == json.loads(json.dumps(want))
    assert want != track_records(GCFF.for_dataset(ds), ds.frames)   # the average changed something
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--average", "-1"]) == 2
    assert "error: --average must be an integer >= 0, got -1" in capsys.readouterr().err


# ------------------------------------------------------------------ calibrating online


def test_calibrate_re_cuts_each_frame_from_the_frames_seen_so_far(load_named):
    """The tracker's groups with calibrate=True are, frame by frame, those of the detector
    calibrated (label-free) on every frame up to that one; the detector stays as it was."""
    import ospace_lib

    det = ospace_lib.pretrained()
    frames = load_named("CoffeeBreak/Seq2").frames[:10]
    tracked = GroupTracker(det, calibrate=True).run(frames)
    for t, (fr, f) in enumerate(zip(tracked, frames)):
        want = sorted(g for g in det.calibrate(frames[:t + 1]).predict_frames([f])[0] if len(g) >= 2)
        assert sorted(fr.member_groups) == want, t
    assert det.thresholds_ == ospace_lib.pretrained().thresholds_
    with pytest.raises(ValueError, match="calibrate needs"):
        GroupTracker(MODEL, calibrate=True)
    with pytest.raises(ValueError, match="margin"):
        GroupTracker(det, calibrate=True, margin=0.1)
    with pytest.raises(ValueError, match="True or False"):
        GroupTracker(det, calibrate="yes")


def test_calibrate_warns_of_units_as_the_plain_tracker_does():
    import ospace_lib
    from ospace_lib.validation import UnitsWarning

    from types import SimpleNamespace

    # a tracker's own frame, orientations in degrees (a Frame would have wrapped them)
    frame = SimpleNamespace(timestamp=4, ids=[1, 2, 3], xy=np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.9]]),
                            yaw=np.array([0.0, 180.0, 270.0]))
    for kw in ({}, {"average": 3}, {"calibrate": True}, {"calibrate": True, "average": 3}):
        with pytest.warns(UnitsWarning, match="degrees"):
            GroupTracker(ospace_lib.pretrained(), **kw).update(frame)


def test_a_tracker_warns_of_units_once_not_every_frame():
    import warnings

    import ospace_lib
    from ospace_lib.validation import UnitsWarning

    for kw in ({}, {"average": 3}, {"calibrate": True}):
        tr = GroupTracker(ospace_lib.pretrained(), **kw)
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            for t in range(5):
                rec = _record(t, [1, 2, 3])
                rec.xy = rec.xy * 100                  # centimetres, every frame
                tr.update(rec)
        units = [w for w in seen if issubclass(w.category, UnitsWarning)]
        assert len(units) == 1 and "frame 0: positions look like centimetres" in str(units[0].message), kw


def test_the_cli_takes_calibrate(synthetic, tmp_path, capsys):
    out = tmp_path / "calibrated.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--calibrate",
                 "--annotated-only"]) == 0
    assert len(out.read_text().splitlines()) == len(synthetic.annotated)
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--method", "gcff",
                 "--calibrate"]) == 2
    assert "error: --calibrate needs a detector with a cut" in capsys.readouterr().err
    assert main(["track", "--data", str(synthetic.gcff), "--out", str(out), "--calibrate", "--margin", "0.1"]) == 2
    assert "error: --calibrate and margin together are not supported" in capsys.readouterr().err


def test_a_bad_parameter_names_itself():
    """The tracker's refusals carry the parameter, which ``track`` turns into its option."""
    from ospace_lib.validation import ParameterError

    det = GCFF(stride=0.7, mdl=3.0)
    for kw, name in (({"smooth": 2.5}, "smooth"), ({"smooth": 3, "k": 4}, "k"), ({"memory": -1}, "memory"),
                     ({"margin": 1.0}, "margin"), ({"margin": 0.1}, "margin"), ({"average": True}, "average"),
                     ({"calibrate": 1}, "calibrate"), ({"calibrate": True}, "calibrate"), ({"T": "2"}, "T"),
                     ({"T": True}, "T"),
                     ({"min_overlap": 0}, "min_overlap")):
        with pytest.raises(ParameterError) as e:
            GroupTracker(det, **kw)
        assert e.value.parameter == name and isinstance(e.value, ValueError), kw


def test_observe_refuses_fractional_ids_and_takes_a_group_of_one_as_someone_alone():
    tr = GroupTracker(GCFF(stride=0.7, mdl=3.0))
    fr = tr.observe(1, [1, 2, 3], [(1,), (2, 3)])
    assert [g.members for g in fr.groups] == [(2, 3)]
    for groups, message in (([(1.5, 2)], "person ids must be whole numbers, got 1.5"),
                            (5, "groups must be a sequence of groups of ids"), (["ab"], "groups must be a sequence")):
        with pytest.raises(ValueError, match=f"frame 2: {message}"):
            tr.observe(2, [1, 2, 3], groups)
    assert [g.members for g in tr.observe(3, [1, 2, 3], iter([[1.0, "2"]])).groups] == [(1, 2)]


def test_update_names_the_frame_of_ragged_positions_and_takes_t_as_the_detectors_do():
    tr = GroupTracker(GCFF(stride=0.7, mdl=3.0), T="T=1")
    assert tr.T == "1" and GroupTracker(GCFF(stride=0.7, mdl=3.0), T=2 / 3).T == "2/3"

    class Ragged:
        timestamp, ids, yaw = 4, [1, 2, 3], [0.0, 0.0, 0.0]
        xy = [[0.0, 0.0], [1.0], [0.0, 1.0]]

    with pytest.raises(ValueError, match="^frame 4: "):
        tr.update(Ragged())


def test_track_takes_gcffs_setting_where_the_recording_has_none(synthetic, tmp_path, capsys):
    from ospace_lib.datasets import load_dataset
    from ospace_lib.tracking import track_records

    out = tmp_path / "t.jsonl"
    assert main(["track", "--data", str(synthetic.dsutils), "--out", str(out), "--method", "gcff"]) == 2
    assert "has no published GCFF parameters (settings_gc.mat); give --stride and --mdl" in capsys.readouterr().err
    assert main(["track", "--data", str(synthetic.dsutils), "--out", str(out), "--method", "gcff",
                 "--stride", "0.7", "--mdl", "3.0"]) == 0
    want = track_records(GCFF(stride=0.7, mdl=3.0), load_dataset(synthetic.dsutils, annotated_only=False).frames)
    assert [json.loads(x) for x in out.read_text().splitlines()] == json.loads(json.dumps(want))
    assert main(["track", "--data", str(synthetic.dsutils), "--out", str(out), "--stride", "0.7"]) == 2
    assert "--method affinity has none" in capsys.readouterr().err
    # --max-gap: every frame after a gap longer than it starts afresh
    assert main(["track", "--data", str(synthetic.dsutils), "--out", str(out), "--method", "gcff",
                 "--stride", "0.7", "--mdl", "3.0", "--max-gap", "1e-9"]) == 0
    gapped = track_records(GCFF(stride=0.7, mdl=3.0), load_dataset(synthetic.dsutils, annotated_only=False).frames,
                           max_gap=1e-9)
    assert [json.loads(x) for x in out.read_text().splitlines()] == json.loads(json.dumps(gapped)) != \
        json.loads(json.dumps(want))
    assert main(["track", "--data", str(synthetic.dsutils), "--out", str(out), "--method", "gcff",
                 "--stride", "0.7", "--mdl", "3.0", "--max-gap", "-1"]) == 2
    assert "--max-gap must be None or a positive finite number" in capsys.readouterr().err


def test_smoothing_waits_for_a_person_the_tracker_lost_for_a_frame():
    # person 3 drops out of the tracks for one frame: the pair votes wait for both
    frames = [_frame(t, [((1, 2, 3), (0.0, 0.0))]) for t in range(8)]
    frames.append(_frame(8, [((1, 2), (0.0, 0.0))]))
    frames += [_frame(t, [((1, 2, 3), (0.0, 0.0))]) for t in (9, 10, 11)]
    out = GroupTracker(MODEL, smooth=5).run(frames)
    assert [fr.member_groups for fr in out[8:]] == [[(1, 2)], [(1, 2, 3)], [(1, 2, 3)], [(1, 2, 3)]]
    assert len({g.id for fr in out[2:] for g in fr.groups}) == 1          # one group, one id throughout
    # gone for the whole window: forgotten, so the trio forms again by votes
    gone = frames[:8] + [_frame(t, [((1, 2), (0.0, 0.0))], alone=()) for t in range(8, 13)] + \
        [_frame(t, [((1, 2, 3), (0.0, 0.0))]) for t in (13, 14, 15, 16)]
    out = GroupTracker(MODEL, smooth=5).run(gone)
    assert [fr.member_groups for fr in out[13:]] == [[(1, 2)], [(1, 2)], [(1, 2, 3)], [(1, 2, 3)]]


def test_an_even_split_gives_the_old_id_to_the_same_half_whatever_the_order():
    ids = []
    for halves in ([(1, 2), (3, 4)], [(3, 4), (1, 2)]):
        tr = GroupTracker(MODEL)
        first = tr.observe(0, [1, 2, 3, 4], [(1, 2, 3, 4)]).groups[0].id
        kept = [g.members for g in tr.observe(1, [1, 2, 3, 4], halves).groups if g.id == first]
        ids.append(kept)
    assert ids == [[(1, 2)], [(1, 2)]]


def test_a_refused_frame_leaves_the_average_as_it_was():
    from ospace_lib.detection import Detector

    class Refuses(Detector):     # refuses anyone past 100 m, as a heatmap refuses a canvas
        def _predict_frame(self, frame, T=None):
            if np.abs(frame.xy).max() > 100:
                raise ValueError("people outside the canvas")
            return MODEL._predict_frame(frame, T=T)

    xy, yaw = _circle((0.0, 0.0), 3)
    tr = GroupTracker(Refuses(), average=3)
    tr.update(Frame(timestamp=0, ids=[1, 2, 3], xy=xy, yaw=yaw))
    with pytest.raises(ValueError, match="frame 1: people outside the canvas"):
        tr.update(Frame(timestamp=1, ids=[1, 2, 3], xy=xy + [[0, 0], [0, 0], [500, 0]], yaw=yaw))
    after = tr.update(Frame(timestamp=2, ids=[1, 2, 3], xy=xy, yaw=yaw))
    assert after.member_groups == [(1, 2, 3)]
    clean = GroupTracker(Refuses(), average=3)       # the same frames, without the refused one
    for t in (0, 2):
        clean.update(Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw))
    assert tr._average._t == clean._average._t == 2
    assert {k: list(v) for k, v in tr._average._seen.items()} == {k: list(v) for k, v in clean._average._seen.items()}


def test_timestamps_of_every_numeric_kind_are_ordered():
    from decimal import Decimal
    from fractions import Fraction

    xy, yaw = _circle((0.0, 0.0), 3)
    for stamps in ([np.array(5.0), np.array(5.0)], [Decimal("5.5"), Decimal("5.5")], [Fraction(11, 2), 5.5],
                   [np.array(6.0), Fraction(11, 2)]):
        tr = GroupTracker(MODEL)
        tr.update(Frame(timestamp=stamps[0], ids=[1, 2, 3], xy=xy, yaw=yaw))
        with pytest.raises(ValueError, match="not after the last frame tracked"):
            tr.update(Frame(timestamp=stamps[1], ids=[1, 2, 3], xy=xy, yaw=yaw))
    tr = GroupTracker(MODEL)
    for t in (Fraction(20001, 2), Decimal("10001"), np.array(10002.5)):
        tr.update(Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw))
    with pytest.raises(ValueError, match="not a finite number"):
        tr.update(Frame(timestamp=Decimal("NaN"), ids=[1, 2, 3], xy=xy, yaw=yaw))
    buf, tr = np.array(0.0), GroupTracker(MODEL)     # one buffer, refilled every frame
    for t in range(3):
        buf[...] = t
        tr.update(Frame(timestamp=buf, ids=[1, 2, 3], xy=xy, yaw=yaw))
    with pytest.raises(ValueError, match="not after the last frame tracked"):
        tr.update(Frame(timestamp=np.array(1.0), ids=[1, 2, 3], xy=xy, yaw=yaw))


def test_a_detector_without_what_the_option_needs_is_refused_with_the_frame_named():
    import ospace_lib

    xy, yaw = _circle((0.0, 0.0), 3)
    f = Frame(timestamp=0, ids=[1, 2, 3], xy=xy, yaw=yaw)
    tr = GroupTracker(ospace_lib.pretrained(), margin=0.1)
    tr.detector = MODEL                      # swapped for one without pair probabilities
    with pytest.raises(ValueError, match=r"frame 0: margin needs the detector's pair probabilities"):
        tr.update(f)
    with pytest.raises(ValueError, match=r"frame 0: observe_affinity needs a detector that clusters"):
        GroupTracker(MODEL).observe_affinity(0, [1, 2], np.eye(2))
    tr = GroupTracker(ospace_lib.pretrained(), calibrate=True)
    tr.detector = ospace_lib.pretrained()
    with pytest.raises(ValueError, match="replaced after it was made with calibrate=True"):
        tr.update(f)
    assert GroupTracker(MODEL, average=3.0).average == 3


def test_input_average_undo_puts_the_last_frame_back():
    rng = np.random.default_rng(0)
    frames = [(ids, rng.uniform(0, 9, (len(ids), 2)), rng.uniform(-3, 3, len(ids)))
              for ids in ([1, 2, 3], [2, 3, 4], [4, 5], [5, 6, 7], [1, 7])]
    for k in range(1, len(frames)):
        one, two = InputAverage(2), InputAverage(2)
        for f in frames[:k]:
            one.update(*f)
            two.update(*f)
        two.update(*frames[k])
        two.undo()                       # people added, dropped from the window and forgotten, all back
        assert two._t == one._t and {p: list(h) for p, h in two._seen.items()} == {p: list(h) for p, h in one._seen.items()}
        nxt = frames[(k + 1) % len(frames)]
        np.testing.assert_array_equal(two.update(*nxt)[0], one.update(*nxt)[0])
    with pytest.raises(ValueError, match="no update to take back"):
        one.undo()
        one.undo()


def test_a_gap_longer_than_max_gap_starts_afresh_and_ids_go_on_counting():
    import datetime as dt

    xy, yaw = _circle((0.0, 0.0), 3)
    for stamps, gap in (([0.0, 1.0, 2.0, 100.0, 101.0], 10.0),
                        ([dt.datetime(2026, 1, 1, 9, 0, s) for s in (0, 1, 2)]
                         + [dt.datetime(2026, 1, 1, 10, 0, 0), dt.datetime(2026, 1, 1, 10, 0, 1)], 60.0),
                        ([dt.time(9, 0, s) for s in (0, 1, 2)] + [dt.time(9, 30), dt.time(9, 30, 1)], 60.0),
                        ([np.datetime64("2026-01-01T09:00:00") + np.timedelta64(s, "s") for s in (0, 1, 2, 3600, 3601)],
                         60.0)):
        frames = [Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw) for t in stamps]
        kept = GroupTracker(MODEL, memory=5, smooth=3, average=3).run(frames)
        gapped = GroupTracker(MODEL, memory=5, smooth=3, average=3, max_gap=gap).run(frames)
        assert len({g.id for fr in kept for g in fr.groups}) == 1         # without max_gap: one group throughout
        old = gapped[2].groups[0].id
        assert [e["type"] for e in gapped[3].events] == ["dissolved"] and gapped[3].events[0]["group"] == old
        assert gapped[3].groups == []                                     # the votes start again: 2 of 3 needed
        assert gapped[4].member_groups == [(1, 2, 3)] and gapped[4].groups[0].id == old + 1
        assert [e["type"] for e in gapped[4].events] == ["formed"]
    # a gap within max_gap changes nothing; unordered timestamps never start afresh
    frames = [Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw) for t in (0, 5, 10)]
    assert [r.record() for r in GroupTracker(MODEL, max_gap=5).run(frames)] == \
        [r.record() for r in GroupTracker(MODEL).run(frames)]
    frames = [Frame(timestamp=None, ids=[1, 2, 3], xy=xy, yaw=yaw) for _ in range(3)]
    assert len({g.id for fr in GroupTracker(MODEL, max_gap=1e-9).run(frames) for g in fr.groups}) == 1
    for bad in (0, -1.0, np.inf, True, "10"):
        with pytest.raises(ValueError, match="max_gap must be None or a positive finite number"):
            GroupTracker(MODEL, max_gap=bad)


def test_a_gap_dissolves_groups_in_memory_and_forgets_positions_and_probabilities_but_a_refused_frame_does_not():
    import datetime as dt

    import ospace_lib

    xy, yaw = _circle((0.0, 0.0), 3)
    trio = [Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw) for t in (0, 1)]
    pair = Frame(timestamp=2, ids=[7, 8], xy=_circle((0.0, 0.0), 2)[0], yaw=_circle((0.0, 0.0), 2)[1])
    # the trio is missing at t=2 (kept by memory); a gap dissolves it and the pair alike
    tr = GroupTracker(MODEL, memory=5, max_gap=10)
    tr.run(trio + [pair])
    after = tr.update(Frame(timestamp=50, ids=[4, 5], xy=xy[:2] + 20, yaw=yaw[:2]))
    assert sorted(e["members"] for e in after.events if e["type"] == "dissolved") == [[1, 2, 3], [7, 8]]
    # average: the positions of before the gap are not averaged into the frame after it
    far = Frame(timestamp=100, ids=[1, 2, 3], xy=xy * 5, yaw=yaw)    # the same people, spread 3.5 m apart
    assert GroupTracker(MODEL, average=5, max_gap=10).run(trio + [far])[-1].groups == []
    assert GroupTracker(MODEL, average=5).run(trio + [far])[-1].member_groups == [(1, 2, 3)]
    # margin: no pair is held by the probabilities of before the gap
    det = ospace_lib.pretrained()
    a = np.full((3, 3), 0.9)
    np.fill_diagonal(a, 1.0)
    b = np.where(np.eye(3, dtype=bool), 1.0, det.cut() - 0.05)      # just under the cut, inside the margin
    held = GroupTracker(det, margin=0.1)
    gapped = GroupTracker(det, margin=0.1, max_gap=10)
    for tracker in (held, gapped):
        tracker.observe_affinity(0, [1, 2, 3], a)
    assert held.observe_affinity(100, [1, 2, 3], b).member_groups == [(1, 2, 3)]
    assert gapped.observe_affinity(100, [1, 2, 3], b).member_groups == []
    # a frame refused after the gap changes nothing: the next frame is as if it never came
    for refuse in (lambda tr: tr.update(Frame(timestamp=100, ids=[1, 2, 3], xy=xy, yaw=yaw)
                                        .replace(xy=np.full((3, 2), np.nan), check_units=False)),
                   lambda tr: tr.observe(100, [1, 2, 3], [[1, 9]])):
        tr = GroupTracker(MODEL, memory=5, smooth=3, max_gap=10)
        tr.run(trio + [Frame(timestamp=2, ids=[1, 2, 3], xy=xy, yaw=yaw)])
        with pytest.raises(ValueError):
            refuse(tr)
        nxt = tr.update(Frame(timestamp=3, ids=[1, 2, 3], xy=xy, yaw=yaw))
        assert nxt.member_groups == [(1, 2, 3)] and nxt.events == []
    # frames without a timestamp between: the gap is counted from the last timestamped one
    frames = [Frame(timestamp=0, ids=[1, 2, 3], xy=xy, yaw=yaw), Frame(timestamp=None, ids=[1, 2, 3], xy=xy, yaw=yaw),
              Frame(timestamp=100, ids=[1, 2, 3], xy=xy, yaw=yaw)]
    out = GroupTracker(MODEL, max_gap=10).run(frames)
    assert out[1].events == [] and [e["type"] for e in out[2].events] == ["dissolved", "formed"]
    # time zones count in a time of day; numpy months are calendar dates
    utc, plus2 = dt.timezone.utc, dt.timezone(dt.timedelta(hours=2))
    for stamps, gap, restarts in (([dt.time(9, 0, tzinfo=utc), dt.time(11, 30, tzinfo=plus2)], 3600, False),
                                  ([np.datetime64("2026-01"), np.datetime64("2026-02")], 86400 * 40, False),
                                  ([np.datetime64("2026-01"), np.datetime64("2026-03")], 86400 * 40, True)):
        out = GroupTracker(MODEL, max_gap=gap).run([Frame(timestamp=t, ids=[1, 2, 3], xy=xy, yaw=yaw) for t in stamps])
        assert bool(out[1].events) == restarts, stamps
    tr = GroupTracker(MODEL, max_gap=10)
    tr.update(Frame(timestamp=np.timedelta64(1, "M"), ids=[1, 2, 3], xy=xy, yaw=yaw))
    with pytest.raises(ValueError, match="max_gap needs timestamps whose differences have a length in seconds"):
        tr.update(Frame(timestamp=np.timedelta64(2, "M"), ids=[1, 2, 3], xy=xy, yaw=yaw))
    assert GroupTracker(MODEL, k=2).k == 2           # k without smoothing: accepted, and unused
