"""The configuration metric: a bound on how far any point of the body travels.

For a change dq, no point of the body (capsule surfaces included) moves more than
``sum_j r_j |dq_j|`` metres, where r_j is 1 for a root translation and, for a rotational DOF,
the largest distance from its joint to any capsule surface point it moves (an upper bound over
all configurations: the sum of the link lengths along the chain plus the capsule radius).
The planner measures distances, step sizes and edge resolutions with it, so "edges are checked
every 2 cm" means every 2 cm of body-point travel, whatever the joints do.
"""
from __future__ import annotations

import numpy as np

from humo.model.skeleton import DOF, HumanModel


def travel_weights(model: HumanModel) -> np.ndarray:
    """(38,) r_j [m per rad, or 1 for translations] such that body-point travel <= r . |dq|."""
    if "travel" in model._cache:
        return model._cache["travel"]
    B = model.n_bodies
    desc = model.descendants()
    # reach[a, b]: an upper bound on the distance from body a's joint to body b's origin
    reach = np.zeros((B, B))
    for b in range(B):
        chain, p = [], b
        while p >= 0:
            chain.append(p)
            p = model.body_parent[p]
        # distance from ancestor a's joint to b's origin <= sum of origin offsets below a
        acc = 0.0
        for child, par in zip(chain[:-1], chain[1:]):
            acc += float(np.linalg.norm(model.body_origin[child]))
            reach[par, b] = acc
    cap_extent = np.zeros(B)  # farthest capsule surface point from each body's origin
    for c, b in enumerate(model.capsule_body):
        e = max(np.linalg.norm(model.capsule_a[c]), np.linalg.norm(model.capsule_b[c])) + model.capsule_radius[c]
        cap_extent[b] = max(cap_extent[b], e)
    w = np.ones(DOF)
    db = model.dof_body()
    for j in range(3, DOF):
        a = db[j]
        subtree = np.flatnonzero(desc[a])
        w[j] = max(reach[a, b] + cap_extent[b] for b in subtree)
    w.setflags(write=False)
    model._cache["travel"] = w
    return w


def travel(model: HumanModel, Qa: np.ndarray, Qb: np.ndarray) -> np.ndarray:
    """Bound [m] on body-point travel between configurations (..., 38) -> (...,)."""
    return np.abs(np.asarray(Qb) - np.asarray(Qa)) @ travel_weights(model)


def body_reach(model: HumanModel) -> np.ndarray:
    """(38, B) R[j, b]: a bound [m per rad, or 1 per m for translations] on how far a unit
    change of DOF j moves any capsule surface point of body b (0 when j does not move b).
    ``max_b sum_j R[j, b] |dq_j|`` over the bodies one cares about is a tighter travel bound
    than :func:`travel`, which takes the worst body of each DOF separately."""
    if "reach" in model._cache:
        return model._cache["reach"]
    B = model.n_bodies
    desc = model.descendants()
    cap_extent = np.zeros(B)
    for c, b in enumerate(model.capsule_body):
        e = max(np.linalg.norm(model.capsule_a[c]), np.linalg.norm(model.capsule_b[c])) + model.capsule_radius[c]
        cap_extent[b] = max(cap_extent[b], e)
    R = np.zeros((DOF, B))
    R[0:3] = 1.0
    db = model.dof_body()
    for b in range(B):
        # distance bound from each ancestor joint to body b's origin: sum of offsets below it
        acc, p, chain = 0.0, b, {b: 0.0}
        while model.body_parent[p] >= 0:
            acc += float(np.linalg.norm(model.body_origin[p]))
            p = model.body_parent[p]
            chain[p] = acc
        for j in range(3, DOF):
            a = db[j]
            if desc[a, b]:
                R[j, b] = chain[a] + cap_extent[b]
    R.setflags(write=False)
    model._cache["reach"] = R
    return R
