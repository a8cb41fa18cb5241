"""Synthetic f-formation scenes: rooms of standing groups, loners and passers-by, with known groups.

Every real dataset draws its own line for "is this person in the group" and has its own
scale, crowd and sensor noise; a pair model trained on three of them learns their
conventions as well as the geometry. Synthetic scenes give the geometry alone, in as
many variations as one wants, to pretrain or augment the pair model
(:class:`~ospace_lib.beyond.affinity.AffinityDetector`).

A scene (:func:`make_scene`) is built as follows; every number is a field of
:class:`SceneConfig` (metres, radians, counts), and every random draw comes from the
``numpy.random.Generator`` passed in, so a seed gives the same scenes on any machine.

1. **Crowd.** The scene is *crowded* with probability ``p_crowded`` (else *sparse*): the
   clear gap between the o-spaces of two groups is drawn from ``gap_crowded`` or
   ``gap_sparse`` (uniform), and the number of groups of two or more from
   ``groups_crowded`` or ``groups_sparse`` (uniform integers, bounds included).
2. **Groups.** Each group's size is drawn from ``size_weights`` (sizes 2..6). Its
   o-space radius is ``radius_base + radius_per_person * size`` times a factor uniform in
   ``radius_spread`` (about 0.4 m for a pair, 0.8 m for six, as annotated in Cocktail
   Party and SALSA). Members stand on the circle around the o-space centre, on an arc of
   ``arc`` (a fraction of the full turn, uniform: 1 is a closed circle, 0.5 a half circle
   as around a poster or a window), evenly spread with an angular jitter of
   ``angle_jitter`` (fraction of the spacing); each is then displaced by
   ``position_noise`` (Gaussian, per axis) and faces the centre up to
   ``orientation_noise`` (Gaussian, radians). With probability ``p_side_by_side`` a pair
   stands side by side facing a common point (an L or side-by-side arrangement) instead.
3. **Placement.** Groups are dropped one at a time at uniform positions of a square floor
   whose side grows with the crowd (``floor_per_group`` m² a group), keeping every two
   o-space circles ``gap`` apart (rejection sampling, ``max_tries`` tries a group; a group
   that does not fit is left out).
4. **Loners.** ``loners`` people (uniform integers) stand alone, at least ``loner_clearance``
   from any group member, facing a uniform direction: they are singletons.
5. **Passers-by.** ``walkers`` people (uniform integers) walk through the room: each
   stands anywhere on the floor, even right beside a group (at least ``walker_clearance``
   from anyone), facing along a uniform walking direction; they are singletons too.
6. **Sensor.** With probability ``p_quantised`` every orientation of the scene is rounded
   to a multiple of ``quantum`` (Coffee Break's are multiples of pi/2).

Ids are ``1..P`` in a shuffled order (so the position in the frame says nothing), groups
are listed with singletons as groups of one, like the annotated datasets.

>>> from ospace_lib.beyond.scenes import make_scenes
>>> frames = make_scenes(3, seed=0)
>>> [len(f.conversational_groups) > 0 for f in frames]
[True, True, True]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..datasets import Frame

__all__ = ["SceneConfig", "make_scene", "make_scenes", "perturb_frame"]


@dataclass(frozen=True)
class SceneConfig:
    """The parameters of :func:`make_scene` (see the module docstring for how each is used).

    Attributes
    ----------
    p_crowded : float
        Probability that a scene is crowded.
    groups_crowded, groups_sparse : (int, int)
        Bounds (inclusive) of the number of groups of two or more in a crowded / sparse scene.
    gap_crowded, gap_sparse : (float, float)
        Bounds of the clear gap (m) between two groups' o-space circles.
    size_weights : tuple of float
        Relative frequency of group sizes 2, 3, 4, 5, 6.
    radius_base, radius_per_person : float
        O-space radius (m) of a group of ``n``: ``radius_base + radius_per_person * n``.
    radius_spread : (float, float)
        Bounds of the factor that radius is multiplied by, per group.
    arc : (float, float)
        Bounds of the fraction of the circle the members spread over.
    angle_jitter : float
        Jitter of each member's place on the circle, as a fraction of the spacing.
    p_side_by_side : float
        Probability that a pair stands side by side facing a common point.
    position_noise : float
        Standard deviation (m, per axis) of each person's displacement.
    orientation_noise : float
        Standard deviation (rad) of each person's orientation about the ideal one.
    floor_per_group : float
        Floor area (m²) a group: the square floor's side is ``sqrt(groups * floor_per_group)``
        (at least 4 m).
    max_tries : int
        Placement tries a group (or a loner, a passer-by) before it is left out.
    loners, walkers : (int, int)
        Bounds (inclusive) of the number of people standing alone / walking past.
    loner_clearance, walker_clearance : float
        Least distance (m) from a loner to any group member / from a passer-by to anyone.
    p_quantised : float
        Probability that a scene's orientations are rounded to multiples of ``quantum``.
    quantum : float
        Orientation step (rad) of a quantised scene.
    """

    p_crowded: float = 0.5
    groups_crowded: tuple = (3, 7)
    groups_sparse: tuple = (1, 3)
    gap_crowded: tuple = (0.2, 0.8)
    gap_sparse: tuple = (1.0, 3.0)
    size_weights: tuple = (0.35, 0.25, 0.18, 0.12, 0.10)
    radius_base: float = 0.28
    radius_per_person: float = 0.08
    radius_spread: tuple = (0.8, 1.25)
    arc: tuple = (0.5, 1.0)
    angle_jitter: float = 0.25
    p_side_by_side: float = 0.15
    position_noise: float = 0.05
    orientation_noise: float = 0.35
    floor_per_group: float = 9.0
    max_tries: int = 200
    loners: tuple = (0, 3)
    walkers: tuple = (0, 2)
    loner_clearance: float = 1.2
    walker_clearance: float = 0.5
    p_quantised: float = 0.15
    quantum: float = np.pi / 2

    def __post_init__(self):
        for name in ("groups_crowded", "groups_sparse", "loners", "walkers"):
            lo, hi = getattr(self, name)
            if not (int(lo) == lo and int(hi) == hi and 0 <= lo <= hi):
                raise ValueError(f"{name} must be two whole numbers 0 <= lo <= hi, got {getattr(self, name)!r}")
        for name in ("gap_crowded", "gap_sparse", "radius_spread", "arc"):
            lo, hi = getattr(self, name)
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
                raise ValueError(f"{name} must be two numbers 0 <= lo <= hi, got {getattr(self, name)!r}")
        if self.arc[1] > 1:
            raise ValueError(f"arc is a fraction of the circle (at most 1), got {self.arc!r}")
        w = np.asarray(self.size_weights, float)
        if w.shape != (5,) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"size_weights must be 5 non-negative weights (sizes 2..6), got {self.size_weights!r}")
        for name in ("p_crowded", "p_side_by_side", "p_quantised"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be a probability, got {getattr(self, name)!r}")

    def as_dict(self) -> dict:
        """The parameters as plain numbers (for a manifest or a report)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _group(size: int, cfg: SceneConfig, rng) -> tuple[np.ndarray, np.ndarray, float]:
    """Members of one group around (0, 0): positions, orientations and the o-space radius."""
    r = (cfg.radius_base + cfg.radius_per_person * size) * rng.uniform(*cfg.radius_spread)
    if size == 2 and rng.random() < cfg.p_side_by_side:
        # side by side (or in an L): both look at a common point ahead of them
        ahead = np.array([0.0, r])
        xy = np.array([[-0.5 * r * 1.2, 0.0], [0.5 * r * 1.2, 0.0]])
        xy += rng.normal(0, cfg.position_noise, xy.shape)
        to = ahead - xy
        yaw = np.arctan2(to[:, 1], to[:, 0])
    else:
        span = 2 * np.pi * rng.uniform(*cfg.arc)
        # a closed circle spaces n people by 2pi/n; an arc by span/(n-1) from end to end
        step = span / size if span >= 2 * np.pi - 1e-9 else span / max(size - 1, 1)
        ang = rng.uniform(0, 2 * np.pi) + step * (np.arange(size) + rng.uniform(-cfg.angle_jitter, cfg.angle_jitter, size))
        xy = r * np.c_[np.cos(ang), np.sin(ang)] + rng.normal(0, cfg.position_noise, (size, 2))
        yaw = np.arctan2(-xy[:, 1], -xy[:, 0])
    yaw = yaw + rng.normal(0, cfg.orientation_noise, size)
    return xy, yaw, r


def make_scene(rng: np.random.Generator, config: SceneConfig | None = None, timestamp=0) -> Frame:
    """One synthetic annotated frame (see the module docstring for the recipe).

    Parameters
    ----------
    rng : numpy.random.Generator
        Every random draw comes from it.
    config : SceneConfig, optional
    timestamp : optional
        The frame's timestamp.

    Returns
    -------
    Frame
        With ``groups`` (every person in exactly one group, singletons as groups of one).
    """
    cfg = config or SceneConfig()
    crowded = rng.random() < cfg.p_crowded
    lo, hi = cfg.groups_crowded if crowded else cfg.groups_sparse
    n_groups = int(rng.integers(lo, hi + 1))
    gap = rng.uniform(*(cfg.gap_crowded if crowded else cfg.gap_sparse))
    side = max(4.0, float(np.sqrt(max(n_groups, 1) * cfg.floor_per_group)))
    w = np.asarray(cfg.size_weights, float)
    sizes = rng.choice(np.arange(2, 7), size=n_groups, p=w / w.sum())
    xy_all, yaw_all, members, circles = [], [], [], []
    for size in sizes:
        gxy, gyaw, r = _group(int(size), cfg, rng)
        for _ in range(cfg.max_tries):
            c = rng.uniform(0, side, 2)
            if all(np.hypot(*(c - c2)) >= r + r2 + gap for c2, r2 in circles):
                circles.append((c, r))
                members.append(list(range(len(xy_all), len(xy_all) + int(size))))
                xy_all.extend(gxy + c)
                yaw_all.extend(gyaw)
                break
    grouped = np.array(xy_all).reshape(-1, 2)

    def place(clearance, against):
        for _ in range(cfg.max_tries):
            p = rng.uniform(-1.0, side + 1.0, 2)
            if len(against) == 0 or np.min(np.hypot(*(against - p).T)) >= clearance:
                return p
        return None

    for kind, (lo, hi), clearance in (("loner", cfg.loners, cfg.loner_clearance),
                                      ("walker", cfg.walkers, cfg.walker_clearance)):
        for _ in range(int(rng.integers(lo, hi + 1))):
            against = grouped if kind == "loner" else np.array(xy_all).reshape(-1, 2)
            p = place(clearance, against)
            if p is not None:
                members.append([len(xy_all)])
                xy_all.append(p)
                yaw_all.append(rng.uniform(-np.pi, np.pi))
    xy = np.array(xy_all, float).reshape(-1, 2)
    yaw = np.array(yaw_all, float)
    if rng.random() < cfg.p_quantised:
        yaw = np.round(yaw / cfg.quantum) * cfg.quantum
    ids = rng.permutation(len(xy)) + 1
    groups = tuple(tuple(sorted(int(ids[k]) for k in g)) for g in members)
    return Frame(timestamp=timestamp, ids=ids, xy=xy, yaw=yaw, groups=groups, check_units=False)


def make_scenes(n: int, seed: int = 0, config: SceneConfig | None = None) -> list[Frame]:
    """``n`` synthetic frames (:func:`make_scene`) from ``numpy.random.default_rng(seed)``;
    timestamps ``0..n-1``. Frames with fewer than two people are redrawn."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        f = make_scene(rng, config, timestamp=len(out))
        if f.n_people >= 2:
            out.append(f)
    return out


def perturb_frame(frame, rng: np.random.Generator, position_sigma: float = 0.0, orientation_sigma: float = 0.0,
                  drop: float = 0.0) -> Frame:
    """A copy of ``frame`` as a worse tracker would see it: Gaussian noise of
    ``position_sigma`` m (per axis) on positions and ``orientation_sigma`` rad on
    orientations, and each person missing with probability ``drop`` (their id leaves the
    groups too; at least one person is kept). Draws come from ``rng`` in a fixed order
    (drop, then positions, then orientations), so a seed gives the same frame."""
    P = frame.n_people
    keep = rng.random(P) >= drop
    if not keep.any():
        keep[int(rng.integers(P))] = True
    xy = frame.xy + rng.normal(0.0, position_sigma, frame.xy.shape) if position_sigma > 0 else frame.xy.copy()
    yaw = frame.yaw + rng.normal(0.0, orientation_sigma, P) if orientation_sigma > 0 else frame.yaw.copy()
    ids = frame.ids[keep]
    kept = set(int(i) for i in ids)
    groups = None
    if frame.groups is not None:
        groups = tuple(g2 for g2 in (tuple(m for m in g if int(m) in kept) for g in frame.groups) if g2)
    return Frame(timestamp=frame.timestamp, ids=ids, xy=xy[keep], yaw=yaw[keep], groups=groups, check_units=False)
