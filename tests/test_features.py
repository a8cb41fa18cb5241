import numpy as np
import pytest

from ospace_lib.datasets import Frame, seq_split
from ospace_lib.features import MAX_PEOPLE, Normalizer, SlotError, encode_scenes, yaw_bucket, yaw_one_hot


def test_yaw_buckets_wrap_around():
    deg = np.radians
    assert yaw_bucket(deg([0.0, 0.1, 359.9, -0.1, 11.2])).tolist() == [0, 0, 0, 0, 0]
    assert yaw_bucket(deg([11.25, 22.5, 33.7])).tolist() == [1, 1, 1]
    # +180 and -180 degrees are the same direction: bucket 8
    assert yaw_bucket([np.pi, -np.pi]).tolist() == [8, 8]
    assert yaw_bucket(deg([90.0, -90.0, 270.0])).tolist() == [4, 12, 12]
    oh = yaw_one_hot(deg([359.0, 1.0, 200.0]))
    assert oh.shape == (3, 16) and np.all(oh.sum(1) == 1)
    assert np.array_equal(oh[0], oh[1]) and oh[2].argmax() == 9


def test_normalizer_fitted_on_training_frames_only(cocktail):
    train = cocktail.frames[seq_split(len(cocktail))["train"]]
    n = Normalizer().fit(train)
    z = np.concatenate([n.transform(f.xy) for f in train])
    assert np.allclose(z.mean(0), 0, atol=1e-9) and np.allclose(z.std(0), 1)
    assert Normalizer.from_state(n.state()).transform([[1.0, 2.0]]).tolist() == n.transform([[1.0, 2.0]]).tolist()


def test_scene_tensor_and_mask(cocktail):
    n = Normalizer().fit(cocktail.frames)
    x, m = encode_scenes(cocktail.frames[:3], n)
    assert x.shape == (3, MAX_PEOPLE, 18) and m.shape == (3, MAX_PEOPLE)
    p = cocktail[0].n_people
    assert m[0, :p].all() and not m[0, p:].any()
    assert np.all(x[0, p:] == 0)
    assert np.all(x[0, :p, 2:].sum(1) == 1)


def test_too_many_people_is_a_clear_error():
    f = Frame(timestamp=42, ids=np.arange(26), xy=np.random.default_rng(0).random((26, 2)), yaw=np.zeros(26))
    n = Normalizer(mean=np.zeros(2), std=np.ones(2))
    with pytest.raises(SlotError, match=r"SALSA: the frame at timestamp 42: 26 people, more than the 25 slots"):
        encode_scenes([f], n, source="SALSA")
    x, m = encode_scenes([f], n, max_people=30)
    assert m.sum() == 26
