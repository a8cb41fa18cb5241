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

    frames = cocktail.frames
    grid = [GCFF(stride=s, mdl=m) for s in (0.5, 0.7, 0.9) for m in (1.0, 3.0, 6.0)]
    per_setting = [g.predict(frames) for g in grid]
    cands = [[p[k] for p in per_setting] for k in range(len(frames))]
    truth = [f.groups for f in frames]
    best_fixed = max(f1_at(truth, p, T_CARD) for p in per_setting)
    _, s = hindsight_choice(truth, cands, T_CARD)
    assert best_fixed < 0.90 < s.f1
