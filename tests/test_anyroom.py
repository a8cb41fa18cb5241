import numpy as np
import pytest
import torch

import ospace_lib
from ospace_lib.beyond.anyroom import AnyRoomConfig, _augment, _pack, _targets, fit_anyroom
from ospace_lib.ospace import scene_offset
from ospace_lib.datasets import Frame, seq_split
from ospace_lib.detector import GroupDetector
from ospace_lib.ospace import Grid, frame_heatmap, person_targets


def test_scene_offset_centres_the_people():
    xy = np.array([[1.0, 2.0], [3.0, 6.0]])
    off = scene_offset(xy, 16.0)
    assert np.allclose((xy + off).min(0) + (xy + off).max(0), [16.0, 16.0])
    with pytest.raises(ValueError, match="more than the 16 m canvas"):
        scene_offset([[0.0, 0.0], [20.0, 0.0]], 16.0)


def test_packed_targets_match_the_reference_heatmap(cocktail):
    grid = Grid((0, 0, 16, 16))
    frames = cocktail.frames[::37]
    xy, yaw, mask, gid = _pack(frames, 25)
    gxy = torch.from_numpy(grid.centres().reshape(-1, 2).astype(np.float32))
    hm, off, grp = _targets(xy, yaw, mask, gid, gxy, 0.7, 0.5)
    for k, f in enumerate(frames):
        placed = f.replace(xy=f.xy + scene_offset(f.xy, 16.0))
        assert np.allclose(hm[k].numpy().reshape(32, 32), frame_heatmap(placed, grid, 0.7), atol=1e-5)
        o, g = person_targets(placed, 0.7)
        assert np.allclose(off[k, : f.n_people].numpy(), o, atol=1e-5)
        assert np.array_equal(grp[k, : f.n_people].numpy().astype(bool), g)


def test_augmentation_is_a_rigid_motion(cocktail):
    cfg = AnyRoomConfig(jitter_xy=0.0, jitter_yaw=0.0)
    xy, yaw, mask, gid = _pack(cocktail.frames[:20], 25)
    gen = torch.Generator().manual_seed(1)
    xy2, yaw2 = _augment(xy, yaw, mask, cfg, gen, torch.tensor([8.0, 8.0]))
    for k in range(20):
        p = int(mask[k].sum())
        d1 = torch.cdist(xy[k, :p], xy[k, :p])
        d2 = torch.cdist(xy2[k, :p], xy2[k, :p])
        assert torch.allclose(d1, d2, atol=1e-4)
        # o-space centres move with the people: transactional points keep their distances too
        t1 = xy[k, :p] + 0.7 * torch.stack([torch.cos(yaw[k, :p]), torch.sin(yaw[k, :p])], -1)
        t2 = xy2[k, :p] + 0.7 * torch.stack([torch.cos(yaw2[k, :p]), torch.sin(yaw2[k, :p])], -1)
        assert torch.allclose(torch.cdist(t1, t1), torch.cdist(t2, t2), atol=1e-4)


@pytest.fixture(scope="module")
def small_anyroom(cocktail):
    sp = seq_split(len(cocktail))
    return fit_anyroom(cocktail.frames[sp["train"]][::2], cocktail.frames[sp["val"]],
                       AnyRoomConfig(epochs=4, patience=4), progress=False)


def test_scene_centred_detector_ignores_where_the_room_is(small_anyroom, cocktail, tmp_path):
    det = small_anyroom
    frames = cocktail.frames[280:300]
    moved = [f.replace(xy=f.xy + np.array([37.0, -12.5])) for f in frames]
    assert det.predict_frames(frames) == det.predict_frames(moved)
    one, far = det.predict(frames[3].xy, frames[3].yaw), det.predict(moved[3].xy, moved[3].yaw)
    assert one.groups == far.groups
    assert np.allclose(one.centres + [37.0, -12.5], far.centres, atol=1e-4)
    again = GroupDetector.load(det.save(tmp_path / "any.npz"))
    assert again.scene_centred and again.predict_frames(frames) == det.predict_frames(frames)


def test_any_room_handles_a_crowd_and_refuses_too_many(small_anyroom, load_named):
    salsa = load_named("SALSA")
    frames = salsa.frames[:5]              # 18 people a frame: more than any training frame
    assert small_anyroom.predict_frames(frames) == [small_anyroom.predict(f.xy, f.yaw).id_groups(f.ids) for f in frames]
    crowd = Frame(timestamp=0, ids=np.arange(30), xy=np.random.default_rng(0).random((30, 2)) * 5, yaw=np.zeros(30))
    with pytest.raises(ValueError, match="30 people, more than the 25 slots"):
        small_anyroom.predict(crowd.xy, crowd.yaw)


def test_committed_pretrained_detector(cocktail):
    det = ospace_lib.pretrained("anyroom")
    assert det.scene_centred
    f = cocktail[300]
    out = det.predict(f.xy, f.yaw)
    assert out.extras["heatmap"].shape == det.grid.shape
    assert len(out.groups) >= 1
    # the o-space centres it reports lie in the room, near the people
    for c in out.centres:
        assert np.min(np.linalg.norm(f.xy - c, axis=1)) < 2.0
