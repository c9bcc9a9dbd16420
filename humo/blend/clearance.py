"""Space clearance, CLR (paper "Space Clearance").

For a node q and a component A_i, fix every other component, draw ``samples``
configurations of A_i uniformly in a neighbourhood of q_i, and count the collision-free ones:
CLR(q_i) = #free / #samples.  Above a threshold (the paper's 50 %) A_i is in open space.

The neighbourhood is a box in joint space scaled by the travel metric
(:mod:`humo.motion.metric`): DOF j varies by ±``reach`` / r_j, so that each DOF alone moves the
body by at most ``reach`` metres (default 0.1 m).  Only A_i's capsules are tested, against
the scene, the floor (support bodies excepted) and the rest of the body.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from humo.model.skeleton import HumanModel
from humo.motion.metric import travel_weights


def clearance_ratio(model: HumanModel, checker, Q: np.ndarray, rng: np.random.Generator, *,
                    samples: int = 1000, reach: float = 0.1, support: Sequence[str] = ("lfoot", "rfoot"),
                    chunk: int = 200_000, progress=None) -> np.ndarray:
    """CLR (T, 5) in [0, 1] for frames Q (T, 38)."""
    Q = np.atleast_2d(Q)
    T = len(Q)
    comps = list(model.components.values())
    half = reach / travel_weights(model)
    out = np.zeros((T, len(comps)))
    names = list(model.components)
    done, total = 0, T * len(comps)
    for k, idx in enumerate(comps):
        bodies = model.component_bodies[names[k]]
        mask = np.isin(model.capsule_body, bodies)
        per = max(1, chunk // samples)
        for a in range(0, T, per):
            block = Q[a:a + per]
            S = np.repeat(block, samples, axis=0)
            lo = np.maximum(S[:, idx] - half[idx], model.lower[idx])
            hi = np.minimum(S[:, idx] + half[idx], model.upper[idx])
            S[:, idx] = rng.uniform(lo, hi)
            hit = np.asarray(checker.in_collision(S, support=tuple(support), capsules=mask), bool)
            out[a:a + per, k] = 1.0 - hit.reshape(len(block), samples).mean(axis=1)
            done += len(block)
            if progress is not None:
                progress.update(done, total, f"CLR {names[k]}")
    return out
