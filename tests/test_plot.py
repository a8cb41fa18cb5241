"""ospace_lib.plot: the one drawing of a frame, and the explorer's callback (no widget needed)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from ospace_lib.baselines.gcff import GCFF
from ospace_lib.datasets import Frame
from ospace_lib.decode import Decoder
from ospace_lib.detection import Detection
from ospace_lib.ospace import Grid, heatmap, ospace_centres
from ospace_lib.plot import GREY, SceneState, draw_frame, draw_scene, group_colours, scene_state

EXTENT = (0.0, 0.0, 6.0, 6.0)


def _pair_and_loner():
    # two people 1.4 m apart facing each other (their o-space is (2.0, 2.0)), one alone far away
    return Frame(timestamp="t", ids=[4, 9, 30], xy=[[1.3, 2.0], [2.7, 2.0], [5.0, 5.0]],
                 yaw=[0.0, np.pi, -np.pi / 2], groups=((4, 9), (30,)))


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_group_colours_grey_for_people_alone_and_one_colour_a_group():
    c = group_colours([4, 9, 30, 31], [(4, 9), (30,)])
    assert c[0] == c[1] != GREY
    assert c[2] == GREY and c[3] == GREY          # a singleton and someone in no group
    c2 = group_colours([1, 2, 3, 4], [(1, 2), (3, 4)])
    assert c2[0] != c2[2], "two groups must get two colours"


def test_draw_frame_draws_people_arrows_heatmap_and_centres():
    f = _pair_and_loner()
    grid = Grid(EXTENT)
    hm = heatmap(ospace_centres(f, 0.7)[1], grid)
    fig, ax = plt.subplots()
    draw_frame(ax, f, grid=grid, hm=hm, extent=EXTENT, proposals=0.7, centres=ospace_centres(f, 0.7)[1],
               labels=True, title="a pair")
    assert len(ax.images) == 1 and ax.images[0].get_array().shape == grid.shape
    quivers = [c for c in ax.collections if isinstance(c, matplotlib.quiver.Quiver)]
    assert len(quivers) == 1 and quivers[0].N == 3, "one arrow a person"
    assert [t.get_text() for t in ax.texts] == ["4", "9", "30"]
    assert ax.get_title() == "a pair"
    # the room is in view, and the limits widen to show people outside it
    assert ax.get_xlim()[0] <= 0 and ax.get_xlim()[1] >= 6
    g = f.replace(xy=np.array([[1.3, 2.0], [2.7, 2.0], [7.5, 5.0]]))
    fig, ax = plt.subplots()
    draw_frame(ax, g, extent=EXTENT)
    assert ax.get_xlim()[1] > 7.5


def test_draw_frame_rejects_a_heatmap_of_another_grid_and_an_image_without_extent():
    f = _pair_and_loner()
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="does not match the grid"):
        draw_frame(ax, f, grid=Grid(EXTENT), hm=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="needs its grid"):
        draw_frame(ax, f, hm=np.zeros((12, 12)))
    with pytest.raises(ValueError, match="extent"):
        draw_frame(ax, f, room_image=np.zeros((10, 10, 3), np.uint8))


def test_figures_module_uses_the_plot_module():
    from ospace_lib.experiments import figures
    from ospace_lib import plot

    assert figures.draw_frame is plot.draw_frame


class OracleHeatmapModel:
    """A heatmap detector without a network: its heatmap marks GCFF's o-spaces, decoded with
    a real Decoder, so scene_state can be tested in milliseconds."""

    def __init__(self):
        self.grid = Grid(EXTENT)
        self.stride = 0.7
        self.gcff = GCFF(stride=0.7, mdl=1.0)
        self.decoder = Decoder(self.grid, self.stride, threshold=0.5, min_dist=0.5, max_dist=0.8)

    def predict(self, xy, yaw):
        xy, yaw = np.asarray(xy, float), np.asarray(yaw, float)
        groups = self.gcff.predict(xy, yaw).groups
        pts = xy + 0.7 * np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
        hm = heatmap([pts[g].mean(axis=0) for g in groups], self.grid)
        lab, centres = self.decoder.decode(hm, xy, yaw)
        return Detection.from_partition(lab, lambda gs: centres[[int(lab[g[0]]) for g in gs]].reshape(-1, 2),
                                        {"heatmap": hm})


def test_scene_state_follows_a_person_who_walks_away():
    model, gcff = OracleHeatmapModel(), GCFF(stride=0.7, mdl=1.0)
    f = _pair_and_loner()
    s = scene_state(f.xy, f.yaw, model, gcff, EXTENT)
    assert isinstance(s, SceneState)
    assert s.model_groups == [(0, 1)] and s.gcff_groups == [(0, 1)]
    assert s.heatmap.shape == model.grid.shape and s.heatmap.max() > 0.7  # (2, 2) is a cell corner: exp(-1/4)
    assert len(s.candidates) == 1 and np.allclose(s.candidates[0], [2.0, 2.0], atol=0.05)
    assert np.allclose(s.proposals[:2], [[2.0, 2.0], [2.0, 2.0]])
    # person 1 turns away and walks off: no group any more, for either method
    xy, yaw = f.xy.copy(), f.yaw.copy()
    xy[1], yaw[1] = [4.5, 0.8], 0.0
    s = scene_state(xy, yaw, model, gcff, EXTENT)
    assert s.model_groups == [] and s.gcff_groups == [] and len(s.candidates) == 0
    # and comes back: the third person joins them, facing the same o-space
    xy = [[1.3, 2.0], [2.7, 2.0], [2.0, 2.7]]
    yaw = [0.0, np.pi, -np.pi / 2]
    s = scene_state(xy, yaw, model, gcff, EXTENT)
    assert s.model_groups == [(0, 1, 2)] and s.gcff_groups == [(0, 1, 2)]


def test_draw_scene_titles_name_each_methods_groups():
    model, gcff = OracleHeatmapModel(), GCFF(stride=0.7, mdl=1.0)
    f = _pair_and_loner()
    fig, axes = plt.subplots(1, 2)
    draw_scene(axes, scene_state(f.xy, f.yaw, model, gcff, EXTENT))
    assert axes[0].get_title() == "model: [(0, 1)]" and axes[1].get_title() == "GCFF: [(0, 1)]"
    assert len(axes[0].images) == 1 and len(axes[1].images) == 0
    # redrawing clears the previous picture
    draw_scene(axes, scene_state(f.xy, f.yaw, model, gcff, EXTENT))
    assert len(axes[0].images) == 1


def test_draw_track_timeline_one_bar_per_run_coloured_by_group_id():
    from ospace_lib.plot import draw_track_timeline
    from ospace_lib.tracking import GroupTracker

    tr = GroupTracker(GCFF(stride=0.7, mdl=3.0))
    tracked = [tr.observe(t, [1, 2, 3, 4], gs) for t, gs in enumerate(
        [[(1, 2)], [(1, 2)], [(1, 2, 3)], [(3, 4)], [(3, 4)]])]
    fig, ax = plt.subplots()
    colours = draw_track_timeline(ax, tracked, times=np.arange(5) * 0.5)
    a, b = tracked[0].groups[0].id, tracked[3].groups[0].id
    assert set(colours) == {a, b} and colours[a] != colours[b]
    bars = ax.patches
    # person 1: one run of 3 frames (ids 1 and 2 in a, then 3 joins; 3 and 4 in b)
    assert len(bars) == 5
    widths = sorted(round(p.get_width(), 6) for p in bars)
    assert widths == [0.5, 1.0, 1.0, 1.5, 1.5]
    assert [t.get_text() for t in ax.texts].count(str(a)) == 3
    assert [tl.get_text() for tl in ax.get_yticklabels()] == ["1", "2", "3", "4"]
    plt.close(fig)
