import pytest

from ospace_lib.metrics import T_ALL, T_CARD, f1_at, match_frame, score_both, score_frames


def test_exact_match():
    c = match_frame([(1, 2), (3, 4, 5)], [(2, 1), (5, 4, 3)])
    assert (c.tp, c.fp, c.fn) == (2, 0, 0)
    assert c.precision == 1 and c.recall == 1


def test_two_thirds_tolerance():
    # true (1,2,3); detected (1,2): 2/max(3,2) = 2/3 -> a match at T=2/3, not at T=1
    assert match_frame([(1, 2, 3)], [(1, 2)], T_CARD).tp == 1
    c = match_frame([(1, 2, 3)], [(1, 2)], T_ALL)
    assert (c.tp, c.fp, c.fn) == (0, 1, 1)
    # an extra member: 3/max(3,4) = 3/4 >= 2/3
    assert match_frame([(1, 2, 3)], [(1, 2, 3, 4)], "2/3").tp == 1
    # half of a pair is not enough: 1/2 < 2/3
    assert match_frame([(1, 2)], [(1, 3)], T_CARD).tp == 0
    # 4 of 6: 4/6 = 2/3 exactly, still a match
    assert match_frame([(1, 2, 3, 4, 5, 6)], [(1, 2, 3, 4)], 2 / 3).tp == 1


def test_singletons_ignored_both_sides():
    c = match_frame([(1, 2), (3,)], [(1, 2), (4,)])
    assert (c.tp, c.fp, c.fn) == (1, 0, 0)


def test_degenerate_frames():
    both_empty = match_frame([(1,), (2,)], [])
    assert both_empty.precision == 1 and both_empty.recall == 1
    none_found = match_frame([(1, 2)], [])
    assert none_found.precision == 1 and none_found.recall == 0
    spurious = match_frame([(1,), (2,)], [(1, 2)])
    assert spurious.precision == 0 and spurious.recall == 1


def test_one_detection_cannot_match_twice():
    c = match_frame([(1, 2, 3), (4, 5, 6)], [(1, 2, 3, 4, 5, 6)], T_CARD)
    assert (c.tp, c.fp, c.fn) == (0, 1, 2)


def test_averages_over_frames_then_f1():
    true = [[(1, 2)], [(1, 2)], [(1, 2), (3, 4)]]
    det = [[(1, 2)], [], [(1, 2), (3, 5)]]
    s = score_frames(true, det)
    # per-frame precision 1, 1, 1/2 ; recall 1, 0, 1/2
    assert s.precision == pytest.approx(2.5 / 3) and s.recall == pytest.approx(1.5 / 3)
    p, r = 2.5 / 3, 1.5 / 3
    assert s.f1 == pytest.approx(2 * p * r / (p + r))
    assert f1_at(true, det) == pytest.approx(s.f1)
    both = score_both(true, det)
    assert set(both) == {"T=2/3", "T=1"}


def test_bad_arguments():
    with pytest.raises(ValueError):
        score_frames([[]], [])
    with pytest.raises(ValueError):
        score_frames([], [])
    with pytest.raises(ValueError):
        match_frame([(1, 2)], [(1, 2)], T=0.5)
    with pytest.raises(ValueError, match="twice"):
        match_frame([(1, 1)], [])
