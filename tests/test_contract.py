"""Every detector against the one contract (in the spirit of scikit-learn's check_estimator).

Each detector of the library runs the same checks: what ``predict`` returns, empty and
one-person frames, ``predict_frames`` agreeing with ``predict``, the one way to pick T,
moving and turning the floor (for the detectors that claim it), the same errors for bad
input, and a checkpoint that loads back to the same groups.
"""

import json

import numpy as np
import pytest

import ospace_lib
from ospace_lib import Detection, Detector
from ospace_lib.beyond.affinity import AffinityDetector
from ospace_lib.baselines.dante import DanteDetector
from ospace_lib.baselines.gcff import GCFF
from ospace_lib.datasets import seq_split
from ospace_lib.train import TrainConfig, fit

#: name -> (floor may move, floor may turn): what each detector promises
INVARIANCE = {"gcff": (True, True), "affinity": (True, True), "anyroom": (True, False), "paper": (False, False),
              "dante": (True, True)}


def _trained(name, cocktail):
    s = seq_split(len(cocktail))
    if name == "paper":
        return fit(cocktail.frames[s["train"]][::8], cocktail.frames[s["val"]], cocktail.extent, None,
                   TrainConfig(epochs=2, patience=2, seed=0, flips=False), progress=False)
    # DANTE, small and briefly trained: pair-centred coordinates, so moving and turning the
    # floor change its inputs by float rounding only
    return DanteDetector(dyad_filters=(16,), context_filters=(32,), dense_units=(64,), max_epochs=3,
                         seed=0).fit(cocktail.frames[s["train"]][::4], cocktail.frames[s["val"]])


@pytest.fixture(scope="module")
def detectors():
    """The detectors, built on first use: the committed ones and GCFF need no dataset, so the
    checks that use no frames (bad input, empty frames) run everywhere."""
    return {"gcff": lambda: GCFF(stride=0.7, mdl=3.0), "affinity": lambda: ospace_lib.pretrained("affinity"),
            "anyroom": lambda: ospace_lib.pretrained("anyroom"), "built": {}}


@pytest.fixture(params=sorted(INVARIANCE))
def named(request, detectors):
    name, built = request.param, detectors["built"]
    if name not in built:
        built[name] = (_trained(name, request.getfixturevalue("cocktail")) if name in ("paper", "dante")
                       else detectors[name]())
    det = built[name]
    det.T = "2/3"
    yield name, det
    det.T = "2/3"


def _frames(cocktail):
    return cocktail.frames[250:290]


def test_predict_returns_a_detection(named, cocktail):
    name, det = named
    assert isinstance(det, Detector)
    for f in _frames(cocktail)[::5]:
        d = det.predict(f.xy, f.yaw)
        # a Detection checks its own consistency (labels, groups, centres: test_detection_checks_itself)
        assert isinstance(d, Detection) and d.n_people == f.n_people
        for k, g in enumerate(d.groups):
            # an o-space centre lies near its members
            assert np.linalg.norm(d.centres[k] - f.xy[g].mean(axis=0)) < 1.5, name


def test_empty_and_one_person_frames(named):
    _, det = named
    for xy, yaw in ((np.zeros((0, 2)), np.zeros(0)), ([], []), ([[1.0, 2.0]], [0.3])):
        d = det.predict(xy, yaw)
        assert d.groups == [] and d.n_people == len(yaw)


def test_predict_frames_agrees_with_predict(named, cocktail):
    _, det = named
    frames = _frames(cocktail)
    batch = det.predict_frames(frames)
    assert len(batch) == len(frames)
    assert batch == [det.predict(f.xy, f.yaw).id_groups(f.ids) for f in frames]
    assert det.predict_frames(cocktail.subset(slice(250, 290))) == batch   # a Dataset works too


def test_predict_frames_takes_a_robots_own_records(named, cocktail):
    """Anything with ids, xy and yaw, not only a Frame: the same groups, and bad records
    refused naming their timestamp (not a crash deep inside the detector)."""
    import types

    _, det = named
    frames = _frames(cocktail)[:6]
    records = [types.SimpleNamespace(timestamp=f.timestamp, ids=f.ids.tolist(), xy=f.xy.tolist(), yaw=f.yaw.tolist())
               for f in frames]
    assert det.predict_frames(records) == det.predict_frames(frames)
    dicts = [json.loads(json.dumps(vars(r))) for r in records]         # the same records read from JSON
    assert det.predict_frames(dicts) == det.predict_frames(frames)
    with pytest.raises(ValueError, match=r"frames\[0\] must have ids, xy and yaw; got dict without 'yaw'"):
        det.predict_frames([{"ids": [1], "xy": [[0.0, 0.0]]}])
    with pytest.raises(ValueError, match=r"got one frame: give \[frame\]"):
        det.predict_frames(dicts[0])
    nan = types.SimpleNamespace(timestamp=8, ids=[1, 2, 3], xy=[[1.0, 1.0], [2.2, np.nan], [0.0, 0.0]], yaw=[0, 3, 1])
    with pytest.raises(ValueError, match=r"frame 8: positions and orientations must be finite"):
        det.predict_frames([nan])
    short = types.SimpleNamespace(timestamp=9, ids=[1, 2], xy=[[1.0, 1.0], [2.2, 1.0], [0.0, 0.0]], yaw=[0, 3, 1])
    with pytest.raises(ValueError, match=r"frame 9: 2 ids for 3 people"):
        det.predict_frames([short])
    with pytest.raises(ValueError, match=r"got one frame: give \[frame\]"):
        det.predict_frames(frames[0])


def test_one_way_to_pick_T(named, cocktail):
    _, det = named
    frames = _frames(cocktail)
    assert det.T == "2/3"
    exact = det.predict_frames(frames, T="1")
    assert det.T == "2/3"                                   # a per-call T changes nothing else
    for spelling in ("1", "T=1", 1):
        det.T = spelling
        assert det.T == "1"
        assert det.predict_frames(frames) == exact
    det.T = "2/3"
    for bad in ("1/2", "0.5", None, "three"):
        with pytest.raises(ValueError, match="T must be '2/3' or '1'"):
            det.T = bad
        if bad is not None:
            with pytest.raises(ValueError, match="T must be '2/3' or '1'"):
                det.predict(frames[0].xy, frames[0].yaw, T=bad)


def test_moving_and_turning_the_floor(named, cocktail):
    name, det = named
    moves, turns = INVARIANCE[name]
    frames = _frames(cocktail)
    base = det.predict_frames(frames)
    a = 0.9
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    moved = [f.replace(xy=f.xy + [31.0, -12.5]) for f in frames]
    turned = [f.replace(xy=f.xy @ R.T, yaw=f.yaw + a) for f in frames]
    if moves:
        assert det.predict_frames(moved) == base
        # a robot's map frame, nearly as far from its origin as positions may be (MAX_POSITION)
        assert det.predict_frames([f.replace(xy=f.xy + [9.9e5, -9.9e5]) for f in frames[::4]]) == base[::4]
        d0, d1 = det.predict(frames[7].xy, frames[7].yaw), det.predict(moved[7].xy, moved[7].yaw)
        assert np.allclose(d0.centres + [31.0, -12.5], d1.centres, atol=1e-4)
    if turns:
        assert det.predict_frames(turned) == base
    if not (moves or turns):
        # a detector bound to its training room says so when handed another room
        with pytest.raises(ValueError, match="trained for the room"):
            det.predict_frames(frames, room_extent=(0.0, 0.0, 99.0, 99.0))


def test_people_out_of_reach_change_nothing(named, cocktail, load_named):
    """A robot passes everyone its tracker sees: a lone passer-by 20 m away, or a whole
    other gathering 30 m away, leaves the others' groups as they were (GCFF, the pair
    detector, DANTE), or, for a detector bound to a grid or canvas, is refused with a
    message, never silently regrouped. SALSA's frames (18 people, doubled to 36) take the
    pair detector's and GCFF's neighbourhood paths, Cocktail Party's their whole-frame ones."""
    name, det = named
    # Cocktail Party's frames 11, 42, 43, 125 and 226: where GCFF's graph cut, run on the
    # whole frame, had pulled a member out of a group towards the far people's centres
    frames = (_frames(cocktail)[::2] + [cocktail.frames[k] for k in (11, 42, 43, 125, 226)]
              + list(load_named("SALSA").frames[::120]))

    def lone(f):
        return f.replace(ids=np.r_[f.ids, 901], xy=np.r_[f.xy, [[f.xy[:, 0].max() + 20, 0.0]]], yaw=np.r_[f.yaw, 0.0])

    def gathering(f):
        return f.replace(ids=np.r_[f.ids, f.ids + 1000], xy=np.r_[f.xy, f.xy + [30.0, 0.0]], yaw=np.r_[f.yaw, f.yaw])

    if name in ("anyroom", "paper"):
        with pytest.raises(ValueError, match="canvas|room|grid"):
            det.predict_frames([gathering(f) for f in frames[:3]])
        return
    base = det.predict_frames(frames)
    for add in (lone, gathering):
        got = [[g for g in gs if max(g) < 900] for gs in det.predict_frames([add(f) for f in frames])]
        assert got == base, (name, add.__name__)


BAD = [
    (np.array([[0.0, np.nan], [1.0, 1.0]]), np.zeros(2), "finite"),
    (np.zeros((2, 2)), np.array([0.0, np.inf]), "finite"),
    (np.zeros((3, 2)), np.zeros(2), "3 positions but 2 orientations"),
    (np.zeros((2, 3)), np.zeros(2), r"shape \(P, 2\)"),       # transposed (2, P): refused, not reshaped
    (np.zeros(4), np.zeros(2), r"shape \(P, 2\)"),
    ([["a", "b"]], [0.0], "must be numbers"),
    (np.zeros((2, 2)), np.zeros((2, 1)), r"shape \(P,\)"),
    (np.zeros((2, 2)), None, r"orientations missing \(None\)"),   # GCFF's old batch call too
    (None, np.zeros(2), r"positions missing \(None\)"),
]


@pytest.mark.parametrize("xy,yaw,message", BAD)
def test_the_same_errors_for_bad_input(named, xy, yaw, message):
    _, det = named
    with pytest.raises(ValueError, match=message):
        det.predict(xy, yaw)


def test_a_checkpoint_gives_back_the_same_groups(named, cocktail, tmp_path):
    name, det = named
    if not hasattr(det, "save"):
        assert name == "gcff"          # GCFF is two numbers, nothing to save
        return
    det.T = "1"
    path = det.save(tmp_path / f"{name}.npz")
    again = ospace_lib.load(path)
    assert type(again) is type(det) and again.T == "1"
    frames = _frames(cocktail)
    for T in ("2/3", "1"):
        assert again.predict_frames(frames, T=T) == det.predict_frames(frames, T=T)
    assert path.read_bytes() == again.save(tmp_path / "twice.npz").read_bytes()   # same detector, same bytes


def test_track_refuses_a_room_the_detector_was_not_trained_for(detectors, cocktail, synthetic, tmp_path, capsys):
    """As predict does: the paper's model reads positions in its training room's coordinates."""
    from ospace_lib.cli import main

    built = detectors["built"]
    if "paper" not in built:
        built["paper"] = _trained("paper", cocktail)
    det = built["paper"]
    det.check_room(cocktail.extent)                                  # its own room: no complaint
    with pytest.raises(ValueError, match="trained for the room"):
        det.check_room((0.0, 0.0, 99.0, 99.0))
    path = det.save(tmp_path / "paper.npz")
    out = tmp_path / "track.jsonl"
    assert main(["track", "--data", str(synthetic.gcff), "--method", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "trained for the room" in err and str(synthetic.gcff) in err and not out.exists()


def test_a_detector_of_one_room_takes_its_slices_and_refuses_people_off_its_grid(detectors, cocktail):
    """Bound to its training room's grid, the paper's model cannot place an o-space off it:
    a person there would be left alone without a word. A room inside the grid passes."""
    from ospace_lib.datasets import load_dataset
    from ospace_lib.detector import ROOM_MARGIN

    built = detectors["built"]
    if "paper" not in built:
        built["paper"] = _trained("paper", cocktail)
    det = built["paper"]
    det.check_room((0.5, 0.5, 4.5, 5.5))                 # a part of the room
    det.check_room(load_dataset("dsutils/CocktailParty").extent)   # the same room, its extent drawn round its people
    with pytest.raises(ValueError, match=r"not \(-1.8, 1.0, 4.8, 4.5\), which reaches 1.80 m past it"):
        det.check_room((-1.8, 1.0, 4.8, 4.5))
    f = cocktail.frames[3]
    edge = f.xy.copy()
    edge[0] = [5.0 + ROOM_MARGIN - 0.01, 3.0]            # just inside the margin: taken
    assert len(det.predict(edge, f.yaw).labels) == f.n_people
    off = f.xy.copy()
    off[0] = [8.0, 3.0]
    with pytest.raises(ValueError, match=r"1 of 6 people \(id 0\) stand up to 3.00 m outside the room"):
        det.predict(off, f.yaw)
    with pytest.raises(ValueError, match=rf"timestamp {f.timestamp!r}: 1 of 6 people \(id {f.ids[0]}\)"):
        det.predict_frames([f.replace(xy=off)])           # a plain list of frames, no extent to check
    with pytest.raises(ValueError, match="outside the extent given for training"):
        fit(cocktail.frames[:8], cocktail.frames[8:12], (0.0, 0.0, 3.0, 3.0), None,
            TrainConfig(epochs=1, seed=0, flips=False), progress=False)


def test_detection_checks_itself():
    Detection(labels=[0, 0, -1], groups=[[0, 1]], centres=[[0.5, 0.0]])
    with pytest.raises(ValueError, match="labels do not match"):
        Detection(labels=[0, -1, 0], groups=[[0, 1]], centres=[[0.5, 0.0]])
    with pytest.raises(ValueError, match="1 groups but 0 centres"):
        Detection(labels=[0, 0], groups=[[0, 1]], centres=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="not two or more"):
        Detection(labels=[0, -1], groups=[[0]], centres=[[0.0, 0.0]])
    d = Detection(labels=[-1, 0, 0], groups=[[1, 2]], centres=[[0.5, 0.0]], extras={"heatmap": np.zeros((2, 2))})
    assert d.id_groups([7, 3, 5]) == [(3, 5)]
    with pytest.warns(DeprecationWarning, match="attributes"):
        assert d["groups"] == [[1, 2]] and d["heatmap"].shape == (2, 2)


def test_a_sequence_of_frames_is_asked_for_by_name():
    for bad in (None, 5, "frames"):
        with pytest.raises(ValueError, match="this takes a sequence of frames"):
            GCFF(stride=0.7, mdl=3.0).predict_frames(bad)


def test_a_threshold_is_read_as_the_metric_reads_it():
    from fractions import Fraction

    from ospace_lib.detection import t_key

    for T in ("2/3", "T=2/3", Fraction(2, 3), 2 / 3, 0.667, "0.667", np.float32(2 / 3)):
        assert t_key(T) == "2/3", T
    for T in ("1", "T=1", 1, 1.0, "0.9999"):
        assert t_key(T) == "1", T
    for T in (True, None, "x", 0.5, "0.75"):
        with pytest.raises(ValueError, match="T must be '2/3' or '1'"):
            t_key(T)


def test_training_and_loading_leave_the_callers_random_streams_alone(cocktail, tmp_path):
    """No hidden global state: fitting any detector, loading a checkpoint or saving one
    leaves NumPy's and torch's global random streams and torch's deterministic mode as the
    caller had them (training seeds its own streams, inside)."""
    import torch

    from ospace_lib.beyond.anyroom import AnyRoomConfig, fit_anyroom

    frames, val = cocktail.frames[:8], cocktail.frames[8:12]
    np.random.seed(123)
    torch.manual_seed(5)
    before = np.random.get_state()[1].copy(), torch.random.get_rng_state().clone()
    deterministic = torch.are_deterministic_algorithms_enabled()

    def unchanged(what):
        assert np.array_equal(np.random.get_state()[1], before[0]), f"{what} moved NumPy's global stream"
        assert torch.equal(torch.random.get_rng_state(), before[1]), f"{what} moved torch's global stream"
        assert torch.are_deterministic_algorithms_enabled() == deterministic, f"{what} left torch's mode changed"

    paper = fit(frames, val, cocktail.extent, None, TrainConfig(epochs=1, seed=0, flips=False), progress=False)
    unchanged("train.fit")
    fit_anyroom(frames, val, AnyRoomConfig(epochs=1, patience=1), progress=False)
    unchanged("fit_anyroom")
    dante = DanteDetector(dyad_filters=(8,), context_filters=(8,), dense_units=(8,), max_epochs=1).fit(frames, val)
    unchanged("DanteDetector.fit")
    for det, name in ((paper, "paper.npz"), (dante, "dante.npz")):
        det.save(tmp_path / name)
        unchanged(f"saving {name}")
        ospace_lib.load(tmp_path / name)
        unchanged(f"loading {name}")
    ospace_lib.pretrained("anyroom")
    unchanged('pretrained("anyroom")')
    # (building the room encoder's MobileNet outside training does draw from torch's stream:
    # the paper's recipe builds it inside its seeded block, and its trained detectors depend on it)
    # and the seeds inside still make training deterministic
    again = fit(frames, val, cocktail.extent, None, TrainConfig(epochs=1, seed=0, flips=False), progress=False)
    np.testing.assert_array_equal(again.predict(frames[0].xy, frames[0].yaw).extras["heatmap"],
                                  paper.predict(frames[0].xy, frames[0].yaw).extras["heatmap"])


def test_get_params_and_sklearn_clone_rebuild_an_unfitted_detector_with_the_same_parameters():
    from sklearn.base import clone

    g = clone(GCFF(stride=0.5, mdl=1.0, max_iter=5, split=False))     # GCFF stores what it is given
    assert (g.stride, g.mdl, g.max_iter, g.split) == (0.5, 1.0, 5, False)
    det = ospace_lib.pretrained()
    fresh = type(det)(**det.get_params(deep=False))
    assert fresh.get_params() == det.get_params()
    with pytest.raises(Exception, match="not fitted|fit"):
        fresh.predict([[0, 0], [1.2, 0]], [0.0, np.pi])
    d = DanteDetector(dyad_filters=(8,), max_epochs=2, seed=3)
    assert DanteDetector(**d.get_params(deep=True)).get_params() == d.get_params()
    # scikit-learn's clone checks that each parameter comes back as the very object it passed
    for one in (det, d, DanteDetector(dyad_filters=[8.0, 16]), AffinityDetector(gcff_grid=[[0.5, 1], [0.7, 3]])):
        copy = clone(one)
        assert type(copy) is type(one) and copy.get_params() == one.get_params()
    assert clone(d).dyad_filters == (8,) and clone(DanteDetector(dyad_filters=[8.0, 16])).dyad_filters == (8, 16)
    with pytest.raises(Exception, match="not fitted|fit"):
        clone(det).predict([[0, 0], [1.2, 0]], [0.0, np.pi])
