import numpy as np
import pytest

from ospace_lib.datasets import Frame, seq_split
from ospace_lib.decode import Decoder, assign, find_peaks, merge_candidates, tune
from ospace_lib.metrics import score_both
from ospace_lib.ospace import Grid, fit_stride, frame_heatmap, heatmap

G = Grid((0, 0, 5, 6))


def test_nms_finds_separate_peaks_and_refines():
    h = heatmap([[1.1, 1.4], [3.9, 4.6]], G, 0.5)
    c, s = find_peaks(h, G, threshold=0.5)
    assert len(c) == 2 and np.all(s >= 0.5)
    found = sorted(map(tuple, np.round(c, 6)))
    assert np.allclose(found, [(1.1, 1.4), (3.9, 4.6)], atol=1e-6)  # exact for a Gaussian
    c0, _ = find_peaks(h, G, threshold=0.5, refine=False)
    assert np.allclose(sorted(map(tuple, c0)), [(1.25, 1.25), (3.75, 4.75)])


def test_nms_threshold_and_flat_map():
    h = 0.3 * heatmap([[2.0, 2.0]], G, 0.5)
    assert len(find_peaks(h, G, threshold=0.5)[0]) == 0
    assert len(find_peaks(np.zeros(G.shape), G, threshold=0.1)[0]) == 0
    with pytest.raises(ValueError, match="shape"):
        find_peaks(np.zeros((3, 3)), G)
    with pytest.raises(ValueError, match="non-finite"):
        find_peaks(np.full(G.shape, np.nan), G)


def test_merge_keeps_the_stronger():
    c, s = merge_candidates([[0, 0], [0.4, 0], [3, 3]], [0.6, 0.9, 0.5], min_dist=1.0)
    assert np.allclose(c, [[0.4, 0], [3, 3]]) and np.allclose(s, [0.9, 0.5])


def test_assignment_within_max_distance():
    xy = [[1.0, 1.0], [2.4, 1.0], [4.0, 5.0]]
    yaw = [0.0, np.pi, 0.0]
    lab = assign(xy, yaw, [[1.7, 1.0]], stride=0.7, max_dist=0.5)
    assert lab.tolist() == [0, 0, -1]
    # a candidate that would hold one person makes no group
    assert assign(xy, yaw, [[4.7, 5.0]], 0.7, 0.5).tolist() == [-1, -1, -1]


def test_decoder_returns_groups_and_centres():
    f = Frame(timestamp=0, ids=[7, 8, 9], xy=[[1.0, 1.0], [2.4, 1.0], [4.0, 5.0]], yaw=[0.0, np.pi, 0.0])
    h = heatmap([[1.7, 1.0]], G)
    d = Decoder(G, stride=0.7, threshold=0.5, min_dist=1.0, max_dist=0.6)
    assert d.groups(h, f) == [(7, 8)]
    lab, centres = d.decode(h, f.xy, f.yaw)
    assert lab.tolist() == [0, 0, -1] and np.allclose(centres, [[1.7, 1.0]], atol=1e-6)


def test_oracle_decoding_of_true_heatmaps(cocktail):
    """Decoding the true heatmaps, tuned on validation, reaches T=2/3 F1 >= 0.95 (the paper's oracle)."""
    g = Grid(cocktail.extent)
    sp = seq_split(len(cocktail))
    stride = fit_stride(cocktail.frames[sp["train"]], 0.7)
    hms = [frame_heatmap(f, g, 0.7) for f in cocktail]
    dec, info = tune(hms[sp["val"]], cocktail.frames[sp["val"]], g, stride, T="2/3")
    pred = [dec.groups(h, f) for h, f in zip(hms, cocktail.frames)]
    s = score_both([f.groups for f in cocktail], pred)
    assert s["T=2/3"].f1 >= 0.95
    assert info["f1"].shape == (len(info["values"]["threshold"]), len(info["values"]["min_dist"]),
                                len(info["values"]["max_dist"]))
