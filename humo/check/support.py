"""Which contact groups support the body at each frame, and how far a planted foot slides.

Two sources, chosen per artifact kind (documented in ``docs/check.md``):

- **phase** (an HMP with its ``phase`` array, see :mod:`humo.plan.planner`): frames of the
  walk phase (phase 0) stand on the scene's ``start_support``, frames of the act phase
  (phase 1) on its ``goal_support``.  An HMP's feet are held by construction in the act
  phase and glide on the floor in the walk phase, so the scene says which feet carry it.
- **contact** (HMT-I, HMT-II, or an HMP without ``phase``): a group of the scene's supports
  (start and goal together) carries the body at a frame when its lowest contact point is at
  most ``CONTACT_HEIGHT`` above the floor.  A walking gait's swing foot then drops out of the
  polygon and comes back at heel strike.

Floor contact: the capsules of every support group of a frame may touch the floor (in the
contact source, every group of the scene's supports: a swing foot grazing the floor is a
contact, not a collision).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model import kinematics as kin
from humo.model.skeleton import HumanModel

CONTACT_HEIGHT = 0.01  # [m] a contact group this close to the floor is on it


@dataclass(frozen=True, eq=False)
class Supports:
    """Per-frame support.  ``groups``: the distinct support sets (tuples of contact group
    names); ``balance`` (T,) int index into ``groups``: the set whose polygon must hold the
    CoM; ``floor`` (T,) int index into ``groups``: the set whose capsules may touch the floor;
    ``source``: "phase" or "contact"."""

    groups: tuple[tuple[str, ...], ...]
    balance: np.ndarray
    floor: np.ndarray
    source: str


def scene_groups(scene) -> tuple[str, ...]:
    """The scene's support groups, start first, without repeats."""
    return tuple(dict.fromkeys(tuple(scene.start_support) + tuple(scene.goal_support)))


def on_floor(model: HumanModel, Q: np.ndarray, groups, floor_z: float, height: float = CONTACT_HEIGHT) -> np.ndarray:
    """(T, G) bool: group g's lowest contact point is within ``height`` [m] of the floor."""
    low = np.stack([kin.contact_points(model, Q, g)[..., 2].min(-1) for g in groups], axis=-1)
    return low - floor_z <= height


def frame_supports(model: HumanModel, scene, kind: str, arrays: dict, Q: np.ndarray) -> Supports:
    """The :class:`Supports` of frames Q (T, 38) of an artifact of ``kind`` with ``arrays``."""
    T = len(Q)
    phase = arrays.get("phase")
    if kind == "HMP" and phase is not None and np.shape(phase) == (T,):
        groups = (tuple(scene.start_support), tuple(scene.goal_support))
        idx = np.where(np.asarray(phase) == 0, 0, 1).astype(np.int64)
        return Supports(groups, idx, idx, "phase")
    names = scene_groups(scene)
    on = on_floor(model, Q, names, scene.floor_z)
    sets = [tuple(n for n, o in zip(names, row) if o) for row in on]
    groups = tuple(dict.fromkeys(sets + [names]))
    balance = np.array([groups.index(s) for s in sets], dtype=np.int64)
    return Supports(groups, balance, np.full(T, groups.index(names), np.int64), "contact")


@dataclass(frozen=True)
class Stance:
    """One stance of one foot: frames ``start``..``end`` (inclusive) on the floor, and the
    largest horizontal distance [m] any of its contact points moved from where it was at
    ``start``."""

    foot: str
    start: int
    end: int
    slide: float


def foot_skate(model: HumanModel, Q: np.ndarray, feet, floor_z: float, height: float = CONTACT_HEIGHT) -> tuple[Stance, ...]:
    """Stances of each group in ``feet`` over frames Q (T, 38), in foot then time order.

    A stance is a maximal run of frames where the group is on the floor (:func:`on_floor`).
    Its slide is how far any contact point moved horizontally *while that point was on the
    floor* (within ``height``), from where it was when it came down within the stance: a heel
    that lifts as the foot rolls onto its toes moves, but does not slide on the floor.
    Vectorised over frames: each frame's displacement from the start of its point's run,
    reduced per stance."""
    out = []
    on = on_floor(model, Q, feet, floor_z, height)  # (T, G)
    T = len(Q)
    idx = np.arange(T)
    for g, name in enumerate(feet):
        f = on[:, g]
        if not f.any():
            continue
        P = kin.contact_points(model, Q, name)  # (T, K, 3)
        edges = np.diff(np.concatenate([[0], f.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        # each point's own runs on the floor, inside the foot's stances
        p_on = (P[..., 2] - floor_z <= height) & f[:, None]  # (T, K)
        first = np.r_[p_on[:1], p_on[1:] & ~p_on[:-1]]        # (T, K) a point comes down
        run_start = np.maximum.accumulate(np.where(first, idx[:, None], 0), axis=0)
        ref = np.take_along_axis(P[..., :2], run_start[..., None], axis=0)
        disp = np.where(p_on, np.linalg.norm(P[..., :2] - ref, axis=-1), 0.0).max(-1)  # (T,)
        slide = np.maximum.reduceat(disp, starts)
        out.extend(Stance(name, int(s), int(e), float(v)) for s, e, v in zip(starts, ends, slide))
    return tuple(out)
