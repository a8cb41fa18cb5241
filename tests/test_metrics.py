from fractions import Fraction

import numpy as np
import pytest

from ospace_lib.datasets import load_dataset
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
    # score_both is the score at each standard T; here T=1 gives the same (every match is exact)
    both = score_both(true, det)
    for T in ("T=2/3", "T=1"):
        assert (both[T].precision, both[T].recall, both[T].f1) == pytest.approx((s.precision, s.recall, s.f1))
    loose = score_both([[(1, 2, 3)]], [[(1, 2)]])          # 2/3 of the group: a match at T=2/3 only
    assert (loose["T=2/3"].f1, loose["T=1"].f1) == (1.0, 0.0)


def test_bad_arguments():
    with pytest.raises(ValueError):
        score_frames([[]], [])
    with pytest.raises(ValueError):
        score_frames([], [])
    with pytest.raises(ValueError):
        match_frame([(1, 2)], [(1, 2)], T=0.5)
    with pytest.raises(ValueError, match="twice"):
        match_frame([(1, 1)], [])


def test_hindsight_choice_picks_the_best_candidate_per_frame():
    from ospace_lib.metrics import hindsight_choice

    truth = [[(1, 2, 3)], [(1, 2), (3, 4)]]
    cands = [[[(1, 2)], [(1, 2, 3)], []],            # exact at index 1
             [[(1, 2, 3, 4)], [(1, 2)], [(1, 2), (3, 4)]]]
    choice, s = hindsight_choice(truth, cands, T_ALL)
    assert choice == [1, 2]
    assert s.f1 == 1.0
    # at T=2/3, {1,2} already matches {1,2,3}: the first of the tied candidates wins
    choice, _ = hindsight_choice(truth, cands, T_CARD)
    assert choice[0] == 0
    # never below any single candidate used throughout
    for k in range(3):
        assert s.f1 >= f1_at(truth, [cands[0][k], cands[1][k]], T_ALL)
    with pytest.raises(ValueError, match="frame 1 has no candidate"):
        hindsight_choice(truth, [cands[0], []])
    with pytest.raises(ValueError, match="candidates for 1 frames"):
        hindsight_choice(truth, cands[:1])


def test_gcff_settings_chosen_in_hindsight_leave_headroom(cocktail):
    # Lesson 10's finding: on Cocktail Party some GCFF setting is (nearly) right in almost
    # every frame, so choosing the setting per frame, not new candidates, is what limits F1.
    from ospace_lib.baselines.gcff import GCFF
    from ospace_lib.metrics import hindsight_choice

    from conftest import gcff_groups

    frames = cocktail.frames
    grid = [GCFF(stride=s, mdl=m) for s in (0.5, 0.7, 0.9) for m in (1.0, 3.0, 6.0)]
    per_setting = [gcff_groups(g, frames) for g in grid]
    cands = [[p[k] for p in per_setting] for k in range(len(frames))]
    truth = [f.groups for f in frames]
    best_fixed = max(f1_at(truth, p, T_CARD) for p in per_setting)
    _, s = hindsight_choice(truth, cands, T_CARD)
    assert best_fixed < 0.90 < s.f1


# ------------------------------------------------------------------------ synthetic data
# The synthetic dataset (tests/synthetic.py, written at test time) has obvious groups:
# the metric, GCFF and the committed detector are checked on it with or without the
# real datasets.

# A known wrong prediction for the five annotated synthetic frames, and per frame the
# (precision, recall) it must get at T=2/3 and at T=1.
WRONG = [
    # truth (3,7) (11,12,20): (11,12) is 2/3 of (11,12,20), a match at T=2/3 only
    ([(3, 7), (11, 12)], (1, 1), (1 / 2, 1 / 2)),
    # truth (3,7,11) (12,20): nothing found
    ([], (1, 0), (1, 0)),
    # truth (3,7,11,12) (20,21): one group of all six holds 4/6 of the four, a match at
    # T=2/3; it cannot also match (20,21)
    ([(3, 7, 11, 12, 20, 21)], (1, 1 / 2), (0, 0)),
    # truth: nobody in a group; a spurious pair
    ([(3, 7)], (0, 1), (0, 1)),
    # truth (3,7) (11,12) (20,21): exact, in another order and spelling
    ([(21, 20), (7, 3), (12, 11)], (1, 1), (1, 1)),
]


def test_synthetic_truth_scores_perfectly_against_itself(synthetic):
    truth = [f.groups for f in synthetic.annotated]
    both = score_both(truth, truth)
    for T in ("T=2/3", "T=1"):
        assert (both[T].precision, both[T].recall, both[T].f1) == (1.0, 1.0, 1.0)


def test_synthetic_known_wrong_prediction(synthetic):
    truth = [f.groups for f in synthetic.annotated]
    det = [w[0] for w in WRONG]
    for t, (d, card, full) in zip(truth, WRONG):
        for T, want in ((T_CARD, card), (T_ALL, full)):
            c = match_frame(t, d, T)
            assert (c.precision, c.recall) == pytest.approx(want), (t, d, T)
    both = score_both(truth, det)
    # T=2/3: precision (1+1+1+0+1)/5 = 0.8, recall (1+0+0.5+1+1)/5 = 0.7
    card = both["T=2/3"]
    assert (card.precision, card.recall) == pytest.approx((0.8, 0.7))
    assert card.f1 == pytest.approx(2 * 0.8 * 0.7 / 1.5)  # 0.74667
    # T=1: precision (0.5+1+0+0+1)/5 = 0.5, recall (0.5+0+0+1+1)/5 = 0.5
    full = both["T=1"]
    assert (full.precision, full.recall, full.f1) == pytest.approx((0.5, 0.5, 0.5))


def test_gcff_finds_the_synthetic_groups(synthetic):
    from ospace_lib.baselines.gcff import GCFF

    from conftest import gcff_groups

    for folder in (synthetic.gcff, synthetic.dsutils):
        ds = load_dataset(folder)
        found = gcff_groups(GCFF(stride=0.7, mdl=3.0), ds.frames)
        truth = [sorted(tuple(sorted(g)) for g in f.conversational_groups) for f in synthetic.annotated]
        assert found == truth
        assert score_both([f.groups for f in ds], found)["T=1"].f1 == 1.0


def test_pretrained_detector_finds_the_synthetic_groups(synthetic):
    from conftest import detect_groups, pretrained_detector

    det = pretrained_detector()
    ds = load_dataset(synthetic.dsutils)
    for f, t in zip(ds, synthetic.annotated):
        found = [tuple(sorted(int(f.ids[p]) for p in g)) for g in detect_groups(det, f.xy, f.yaw)]
        assert sorted(found) == sorted(tuple(sorted(g)) for g in t.conversational_groups), f.timestamp


def test_a_threshold_means_the_same_however_it_is_spelled():
    from decimal import Decimal

    true, found = [(1, 2, 3)], [(1, 2)]                 # 2 of 3: a match at 2/3, not at 1
    for T in ("2/3", "T=2/3", "0.667", 0.667, 2 / 3, np.float32(2 / 3), Decimal("0.6667"), Fraction(2, 3)):
        assert match_frame(true, found, T).tp == 1, T
    for T in ("1", "T=1", 1, 1.0, np.int64(1)):
        assert match_frame(true, found, T).tp == 0, T
    for T in (None, True, "x", float("nan"), "0.4", [2 / 3]):
        with pytest.raises(ValueError, match="T must be"):
            match_frame(true, found, T)


def test_a_fractional_id_is_refused_not_truncated():
    assert match_frame([(1, 2, 3)], [(1.0, 2.0, "3")], 1).tp == 1   # whole numbers, however spelled
    for bad in ((1.5, 2, 3.9), (True, 2), (1, float("nan"))):
        with pytest.raises(ValueError, match="person ids must be whole numbers"):
            match_frame([(1, 2, 3)], [bad], 1)
