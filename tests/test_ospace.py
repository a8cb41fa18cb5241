import numpy as np
import pytest

from ospace_lib.augment import FLIPS, flip_array, flip_frame
from ospace_lib.datasets import Frame, seq_split
from ospace_lib.ospace import (Grid, extent_holding, fit_stride, frame_heatmap, heatmap, ospace_centres,
                               transactional_points)


def test_ospace_centre_of_a_facing_pair():
    # two people 1.4 m apart facing each other: the o-space is midway
    f = Frame(timestamp=0, ids=[1, 2, 3], xy=[[1.0, 1.0], [2.4, 1.0], [4.0, 4.0]], yaw=[0.0, np.pi, 0.0],
              groups=((1, 2), (3,)))
    groups, c = ospace_centres(f, D=0.7)
    assert groups == [(1, 2)] and np.allclose(c, [[1.7, 1.0]])


def test_ospace_centre_is_the_mean_of_transactional_points():
    xy = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 2.0]])
    yaw = np.array([0.3, 2.8, -1.4])
    f = Frame(timestamp=0, ids=[5, 6, 7], xy=xy, yaw=yaw, groups=((5, 6, 7),))
    _, c = ospace_centres(f, D=0.5)
    # each member's point 0.5 m in front of them, written out (not through transactional_points)
    by_hand = np.mean([[x + 0.5 * np.cos(a), y + 0.5 * np.sin(a)] for (x, y), a in zip(xy, yaw)], axis=0)
    assert np.allclose(c[0], by_hand)
    assert np.allclose(transactional_points(xy, yaw, 0.5).mean(0), by_hand)
    # an annotated member with no features in the frame (id 9) is left out of the mean
    groups, c9 = ospace_centres(f.replace(groups=((5, 6, 7, 9),)), D=0.5)
    assert groups == [(5, 6, 7, 9)] and np.allclose(c9[0], by_hand)


def test_grid_of_cocktail_party(cocktail):
    g = Grid(cocktail.extent)
    assert g.shape == (12, 10) and g.n_cells == 120
    assert np.allclose(g.centres()[0, 0], [0.25, 0.25]) and np.allclose(g.centres()[11, 9], [4.75, 5.75])
    # a room that is not a whole number of cells: the grid overhangs equally
    odd = Grid((-1.8, 1.0, 4.8, 4.5))
    assert odd.shape == (7, 14) and np.allclose(odd.origin, [-2.0, 1.0])


def test_heatmap_values():
    g = Grid((0, 0, 5, 6))
    h = heatmap([[1.25, 2.25]], g, sigma=0.5)
    assert h.shape == (12, 10) and h[4, 2] == pytest.approx(1.0) and h.max() == pytest.approx(1.0)
    assert h[4, 3] == pytest.approx(np.exp(-0.25 / 0.5))
    assert heatmap([], g).max() == 0
    two = heatmap([[1.25, 2.25], [3.75, 2.25]], g)
    assert two[4, 2] == pytest.approx(1.0) and two[4, 7] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        heatmap([[0, 0]], g, sigma=0)


def test_heatmap_ignores_order_and_padding_of_people(cocktail, rng):
    g = Grid(cocktail.extent)
    for f in cocktail.frames[::40]:
        perm = rng.permutation(f.n_people)
        shuffled = f.replace(ids=f.ids[perm], xy=f.xy[perm], yaw=f.yaw[perm])
        assert np.array_equal(frame_heatmap(f, g, 0.7), frame_heatmap(shuffled, g, 0.7))


def test_flipped_ground_truth_is_ground_truth_of_flipped_scene(cocktail):
    g = Grid(cocktail.extent)
    for f in cocktail.frames[seq_split(len(cocktail))["train"]][::8]:
        h = frame_heatmap(f, g, 0.7)
        for flip in FLIPS[1:]:
            flipped = flip_frame(f, cocktail.extent, flip)
            assert np.allclose(frame_heatmap(flipped, g, 0.7), flip_array(h, flip), atol=1e-6)
            assert flipped.groups == f.groups


def test_flip_rules():
    f = Frame(timestamp=0, ids=[1], xy=[[1.0, 2.0]], yaw=[0.3])
    fx = flip_frame(f, (0, 0, 5, 6), (True, False))
    assert np.allclose(fx.xy, [[4.0, 2.0]]) and np.allclose(fx.yaw, [np.pi - 0.3])
    fy = flip_frame(f, (0, 0, 5, 6), (False, True))
    assert np.allclose(fy.xy, [[1.0, 4.0]]) and np.allclose(fy.yaw, [-0.3])
    both = flip_frame(fx, (0, 0, 5, 6), (False, True))
    assert np.allclose(both.xy, flip_frame(f, (0, 0, 5, 6), (True, True)).xy)


def test_fitted_stride_is_plausible(cocktail):
    s = fit_stride(cocktail.frames[:256], 0.7)
    # least squares against centres built with D = 0.7 m: a little shorter than D
    assert 0.5 < s < 0.7


def test_person_targets_point_at_the_group_centre():
    from ospace_lib.ospace import person_targets

    f = Frame(timestamp=0, ids=[1, 2, 3], xy=[[1.0, 1.0], [2.4, 1.0], [4.0, 4.0]], yaw=[0.0, np.pi, 0.0],
              groups=((1, 2), (3,)))
    off, grouped = person_targets(f, D=0.7)
    assert grouped.tolist() == [True, True, False]
    assert np.allclose(off, [[0.7, 0.0], [-0.7, 0.0], [0.0, 0.0]])


def test_how_far_a_point_lies_off_the_grid():
    g = Grid((0.0, 0.0, 5.2, 6.0), 0.5)             # 11 cells wide: overhangs 0.15 m each side
    d = g.beyond([[2.0, 3.0], [-0.15, 3.0], [5.55, 3.0], [1.0, -2.0], [-1.0, 9.0], [5.35, 6.0]])
    assert np.allclose(d, [0.0, 0.0, 0.2, 2.0, 3.0, 0.0])
    assert g.beyond(np.zeros((0, 2))).shape == (0,)


def test_the_extent_that_holds_everyone():
    class F:
        def __init__(self, xy):
            self.xy = np.asarray(xy, float)

    inside = [F([[1.0, 1.0], [2.0, 2.0], [4.9, 5.95]])]             # near the walls, not past them
    assert extent_holding((0.0, 0.0, 5.0, 6.0), inside) == (0.0, 0.0, 5.0, 6.0)
    got = extent_holding((0.0, 0.0, 5.0, 6.0), inside + [F([[-2.0, 3.0]]), F([[4.0, 7.25]])])
    assert got == (-2.5, 0.0, 5.0, 7.75) and all(type(v) is float for v in got)
    assert extent_holding((0, 0, 1, 1), []) == (0.0, 0.0, 1.0, 1.0)
