"""The synthetic scene generator: seeded, and its groups are what its parameters say."""

import dataclasses

import numpy as np
import pytest

from ospace_lib.beyond.scenes import SceneConfig, make_scene, make_scenes, perturb_frame


def _index(frame):
    return {int(i): k for k, i in enumerate(frame.ids)}


def test_same_seed_same_scenes_other_seed_other_scenes():
    a, b, c = make_scenes(20, seed=3), make_scenes(20, seed=3), make_scenes(20, seed=4)
    for f, g in zip(a, b):
        assert np.array_equal(f.ids, g.ids) and np.array_equal(f.xy, g.xy) and np.array_equal(f.yaw, g.yaw)
        assert f.groups == g.groups
    assert any(f.n_people != g.n_people or not np.array_equal(f.xy, g.xy) for f, g in zip(a, c))


def test_every_person_is_in_exactly_one_group_of_the_documented_sizes():
    for f in make_scenes(60, seed=0):
        members = [m for g in f.groups for m in g]
        assert sorted(members) == sorted(int(i) for i in f.ids) == list(range(1, f.n_people + 1))
        assert all(1 <= len(g) <= 6 for g in f.groups)
        assert f.annotated and f.n_people >= 2


def test_groups_stand_on_their_o_space_circle_and_face_its_centre():
    # no noise, closed circles: every member exactly on the circle, facing the centre
    cfg = SceneConfig(position_noise=0.0, orientation_noise=0.0, angle_jitter=0.0, arc=(1.0, 1.0),
                      p_side_by_side=0.0, p_quantised=0.0, radius_spread=(1.0, 1.0), loners=(0, 0), walkers=(0, 0))
    for f in make_scenes(30, seed=1, config=cfg):
        pos = _index(f)
        for g in f.conversational_groups:
            idx = [pos[m] for m in g]
            c = f.xy[idx].mean(axis=0)
            r = np.linalg.norm(f.xy[idx] - c, axis=1)
            want = cfg.radius_base + cfg.radius_per_person * len(g)
            assert np.allclose(r, want, atol=1e-9)
            to = np.arctan2(c[1] - f.xy[idx, 1], c[0] - f.xy[idx, 0])
            assert np.allclose(np.cos(f.yaw[idx] - to), 1.0, atol=1e-9)


def test_groups_keep_their_gap_and_loners_their_clearance():
    # closed, evenly spaced circles: the members' mean is the o-space centre
    cfg = SceneConfig(position_noise=0.0, p_side_by_side=0.0, arc=(1.0, 1.0), angle_jitter=0.0,
                      gap_crowded=(0.5, 0.5), gap_sparse=(0.5, 0.5), walkers=(0, 0), loners=(1, 3))
    for f in make_scenes(30, seed=2, config=cfg):
        pos = _index(f)
        circles = []
        for g in f.conversational_groups:
            idx = [pos[m] for m in g]
            c = f.xy[idx].mean(axis=0)
            circles.append((c, np.linalg.norm(f.xy[idx] - c, axis=1).max()))
        for a in range(len(circles)):
            for b in range(a + 1, len(circles)):
                (ca, ra), (cb, rb) = circles[a], circles[b]
                assert np.linalg.norm(ca - cb) >= ra + rb + 0.5 - 1e-6
        grouped = [pos[m] for g in f.conversational_groups for m in g]
        for g in f.groups:
            if len(g) == 1 and grouped:
                d = np.linalg.norm(f.xy[grouped] - f.xy[pos[g[0]]], axis=1).min()
                assert d >= cfg.loner_clearance - 1e-9


def test_crowded_and_sparse_and_quantised_scenes_follow_their_parameters():
    crowded = make_scenes(30, seed=5, config=SceneConfig(p_crowded=1.0, loners=(0, 0), walkers=(0, 0)))
    sparse = make_scenes(30, seed=5, config=SceneConfig(p_crowded=0.0, loners=(0, 0), walkers=(0, 0)))
    assert np.mean([len(f.conversational_groups) for f in crowded]) > np.mean([len(f.conversational_groups) for f in sparse])
    assert all(len(f.conversational_groups) <= 3 for f in sparse)
    q = make_scenes(10, seed=6, config=SceneConfig(p_quantised=1.0))
    for f in q:
        k = f.yaw / (np.pi / 2)
        assert np.allclose(k, np.round(k), atol=1e-9)


def test_walkers_are_singletons_and_config_is_checked():
    cfg = SceneConfig(walkers=(3, 3), loners=(0, 0), groups_crowded=(1, 1), groups_sparse=(1, 1))
    f = make_scene(np.random.default_rng(0), cfg)
    assert sum(len(g) == 1 for g in f.groups) == 3
    assert set(SceneConfig().as_dict()) == {fl.name for fl in dataclasses.fields(SceneConfig)}
    for bad in (dict(arc=(0.5, 1.5)), dict(size_weights=(1, 1)), dict(loners=(3, 1)), dict(p_crowded=2.0)):
        with pytest.raises(ValueError):
            SceneConfig(**bad)


def test_perturb_frame_is_seeded_and_drops_people_from_the_groups(cocktail):
    f = cocktail.frames[300]
    a = perturb_frame(f, np.random.default_rng(1), 0.1, 0.2, 0.3)
    b = perturb_frame(f, np.random.default_rng(1), 0.1, 0.2, 0.3)
    assert np.array_equal(a.xy, b.xy) and np.array_equal(a.ids, b.ids) and a.groups == b.groups
    kept = set(int(i) for i in a.ids)
    assert {m for g in a.groups for m in g} <= kept and len(kept) < f.n_people
    assert all(set(g) <= kept for g in a.groups)
    same = perturb_frame(f, np.random.default_rng(1))
    assert np.array_equal(same.xy, f.xy) and same.groups == tuple(g for g in f.groups)
