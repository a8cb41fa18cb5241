import numpy as np
import pytest
import torch

from ospace_lib.augment import FLIPS, flip_array, flip_frame
from ospace_lib.datasets import seq_split
from ospace_lib.detector import GroupDetector
from ospace_lib.experiments.splits import dataset_room_image
from ospace_lib.features import encode_scenes
from ospace_lib.model import PeopleEncoder, RoomEncoder, mobilenet_weights_path
from ospace_lib.ospace import frame_heatmap
from ospace_lib.train import TrainConfig, example_weights, fit, flipped_examples


@pytest.fixture(scope="module")
def trained(cocktail, tmp_path_factory):
    sp = seq_split(len(cocktail))
    train, val = cocktail.frames[sp["train"]], cocktail.frames[sp["val"]]
    img = dataset_room_image(cocktail, train)
    cfg = TrainConfig(epochs=3, patience=3, seed=0)
    det = fit(train[::4], val, cocktail.extent, img, cfg, progress=False)
    return det, img


def test_people_encoder_is_order_and_padding_invariant(rng):
    torch.manual_seed(0)
    enc = PeopleEncoder(widths=(16, 32)).eval()
    x = torch.from_numpy(rng.normal(size=(1, 6, 18)).astype(np.float32))
    m = torch.ones(1, 6, dtype=torch.bool)
    out = enc(x, m)
    perm = torch.from_numpy(rng.permutation(6))
    # up to rounding: which GEMM tile a slot lands in, and so the order of its sums, depends
    # on the CPU's kernels (on an AMD EPYC a permuted frame differs by about 1e-6 relative)
    torch.testing.assert_close(enc(x[:, perm], m), out, rtol=1e-4, atol=1e-6)
    # more padded slots, even padded with garbage, change nothing: the max is masked
    pad = torch.cat([x, torch.full((1, 19, 18), 5.0)], dim=1)
    pm = torch.cat([m, torch.zeros(1, 19, dtype=torch.bool)], dim=1)
    torch.testing.assert_close(enc(pad, pm), out, rtol=1e-4, atol=1e-6)
    # and zero padding would NOT be inert without the mask (biases make padded slots non-zero)
    assert not torch.allclose(enc(pad, torch.ones_like(pm)), out, rtol=1e-2, atol=1e-3)


def test_network_heatmap_ignores_order_and_padding(trained, cocktail, rng):
    det, _ = trained
    f = cocktail[300]
    perm = rng.permutation(f.n_people)
    shuffled = f.replace(ids=f.ids[perm], xy=f.xy[perm], yaw=f.yaw[perm])
    a = det.predict_heatmaps([f])
    # up to rounding, as in the encoder's test above
    np.testing.assert_allclose(det.predict_heatmaps([shuffled]), a, rtol=1e-4, atol=1e-6)
    x, m = encode_scenes([f], det.normalizer, 25)
    r = torch.from_numpy(det.room_vectors[(False, False)])[None]
    with torch.no_grad():
        few = det.net(torch.from_numpy(x[:, :6]), torch.from_numpy(m[:, :6]), r)
        many = det.net(torch.from_numpy(x), torch.from_numpy(m), r)
    torch.testing.assert_close(few, many, rtol=1e-4, atol=1e-6)


def test_room_encoder_uses_packaged_weights_and_pca_limits(cocktail):
    assert mobilenet_weights_path().name == "mobilenet_v2-b0353104.pth"
    img = dataset_room_image(cocktail, cocktail.frames[:256])
    imgs = [flip_array(img, fl) for fl in FLIPS]
    enc = RoomEncoder().fit(imgs)
    assert enc.dim == 3  # four images span three directions around their mean
    v = enc.transform(imgs)
    assert v.shape == (4, 3)
    # the four flips get four different room vectors
    assert min(np.linalg.norm(v[i] - v[j]) for i in range(4) for j in range(i)) > 0.1


def test_flipped_scene_is_paired_with_the_flipped_room(trained, cocktail):
    det, img = trained
    train = cocktail.frames[:8]
    frames, flip_idx, targets = flipped_examples(train, cocktail.extent, det.grid, 0.7, 0.5, FLIPS)
    for g, k, y, f in zip(frames, flip_idx, targets, train * 4):
        assert np.allclose(g.xy, flip_frame(f, cocktail.extent, FLIPS[k]).xy)
        assert np.allclose(y.reshape(det.grid.shape), frame_heatmap(g, det.grid, 0.7, 0.5))
    # the room vector stored for each flip is the encoder's vector of the flipped image
    for fl in FLIPS:
        expect = det.room_encoder.transform([flip_array(img, fl)])[0]
        assert np.allclose(det.room_vectors[fl], expect, atol=1e-5)


def test_example_weights_balance_single_and_multi_group_frames(cocktail):
    train = cocktail.frames[:256]
    w = example_weights(train)
    multi = np.array([len(f.conversational_groups) > 1 for f in train])
    assert w.mean() == pytest.approx(1.0)
    assert w[multi].sum() == pytest.approx(w[~multi].sum())
    assert w[multi][0] > w[~multi][0]


def test_checkpoint_round_trip(trained, cocktail, tmp_path):
    det, _ = trained
    path = det.save(tmp_path / "model.npz")
    again = GroupDetector.load(path)
    for T in ("2/3", "1"):
        assert again.predict_frames(cocktail.frames, T=T) == det.predict_frames(cocktail.frames, T=T)
        assert again.decoders[T].params() == det.decoders[T].params()
    # the room encoder and the room vectors of every flip come back
    assert again.room_encoder.dim == det.room_encoder.dim
    assert set(again.room_vectors) == set(det.room_vectors)
    assert all(np.array_equal(again.room_vectors[k], v) for k, v in det.room_vectors.items())
    one = again.predict(cocktail[5].xy, cocktail[5].yaw)
    assert np.array_equal(one.extras["heatmap"], det.predict(cocktail[5].xy, cocktail[5].yaw).extras["heatmap"])
    assert one.extras["heatmap"].shape == (12, 10)


def test_bad_checkpoint_and_inputs(tmp_path, trained):
    bad = tmp_path / "x.npz"
    bad.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="not an ospace checkpoint"):
        GroupDetector.load(bad)
    with pytest.raises(FileNotFoundError):
        GroupDetector.load(tmp_path / "none.npz")
    det, _ = trained
    with pytest.raises(ValueError, match="finite"):
        det.predict([[np.nan, 0.0]], [0.0])
    with pytest.raises(ValueError, match="orientations"):
        det.predict([[1.0, 0.0]], [0.0, 1.0])


def test_person_head_learns_offsets_and_is_used_for_decoding(cocktail):
    """Beyond the paper: a per-person head; its proposals replace the fixed stride."""
    sp = seq_split(len(cocktail))
    train, val = cocktail.frames[sp["train"]][::4], cocktail.frames[sp["val"]]
    det = fit(train, val, cocktail.extent, None, TrainConfig(epochs=4, patience=4, person_head=True), progress=False)
    hms, props = det.predict_outputs(val)
    assert hms.shape == (len(val), 12, 10) and len(props) == len(val)
    assert all(p.shape == f.xy.shape for p, f in zip(props, val))
    # the learned proposals are the positions moved by the predicted offsets, order-invariant per person
    f = val[3]
    perm = np.arange(f.n_people)[::-1]
    shuffled = f.replace(ids=f.ids[perm], xy=f.xy[perm], yaw=f.yaw[perm])
    _, p2 = det.predict_outputs([shuffled])
    assert np.allclose(p2[0], props[3][perm], atol=1e-5)
    # the history shows the training loss went down
    assert det.history["train_loss"][-1] < det.history["train_loss"][0]
