"""Pair geometry against the annotators' labels: computed right, and the datasets differ."""

import numpy as np
import pytest

from ospace_lib.beyond.conventions import disputed_pairs, pair_geometry, together_rate
from ospace_lib.datasets import Frame


def _frame():
    # 1 and 2 face each other 1 m apart (one group); 3 stands 2 m to the right of 2, facing away
    return Frame(timestamp=7, ids=[1, 2, 3], xy=[[0, 0], [1, 0], [3, 0]], yaw=[0.0, np.pi, 0.0],
                 groups=((1, 2), (3,)))


def test_pair_geometry_measures_distance_facing_and_label():
    g = pair_geometry([_frame()])
    assert len(g) == 3
    assert np.allclose(g.distance, [1, 3, 2])
    assert np.allclose(g.facing, [1.0, 0.0, -1.0])     # face to face; 1 looks at 3 whose back is turned; back to back
    assert g.together.tolist() == [True, False, False]
    assert g.pair.tolist() == [[0, 1], [0, 2], [1, 2]] and g.frame.tolist() == [0, 0, 0]


def test_together_rate_bins_by_distance_and_filters_by_facing():
    g = pair_geometry([_frame()])
    rate, count = together_rate(g, [0.5, 1.5, 2.5, 3.5])
    assert count.tolist() == [1, 1, 1] and rate.tolist() == [1.0, 0.0, 0.0]
    rate, count = together_rate(g, [0.5, 1.5, 2.5, 3.5], min_facing=0.5)
    assert count.tolist() == [1, 0, 0] and rate[0] == 1.0 and np.isnan(rate[1:]).all()
    with pytest.raises(ValueError, match="increasing"):
        together_rate(g, [1.0, 1.0])


def test_unannotated_frames_are_refused_by_name():
    f = _frame().replace(groups=None)
    with pytest.raises(ValueError, match="frame 7"):
        pair_geometry([f])


def test_the_datasets_draw_the_line_at_different_distances(load_named):
    """At 1.9-2.5 m, facing pairs are mostly together for Cocktail Party's annotators and
    almost never for Coffee Break's: the convention a new room's cut must learn."""
    cp = pair_geometry(load_named("CocktailParty").frames)
    cb = pair_geometry(load_named("CoffeeBreak/Seq1").frames)
    r_cp, n_cp = together_rate(cp, [1.9, 2.5], min_facing=0.3)
    r_cb, n_cb = together_rate(cb, [1.9, 2.5], min_facing=0.3)
    assert n_cp[0] > 100 and n_cb[0] > 100
    assert r_cp[0] > 0.4 and r_cb[0] < 0.05
    d = disputed_pairs(cp, cb)
    assert len(d) > 0 and cp.together[d].all()          # what Cocktail Party groups, Coffee Break would not
    assert np.median(cp.distance[d]) > 1.5                 # mostly the far pairs
