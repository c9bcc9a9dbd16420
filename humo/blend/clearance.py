"""Space clearance, CLR (paper "Space Clearance").

For a node q and a component A_i, every other component is fixed and configurations of A_i
are drawn uniformly in a neighbourhood of q_i; CLR(q_i) = #collision-free / #samples.  Above
the threshold T1 (the paper's 50 %) A_i is in open space.

The neighbourhood is a box in joint space scaled by the travel metric
(:mod:`humo.motion.metric`): DOF j varies by ±``reach`` / r_j, so that each DOF alone moves
the body by at most ``reach`` metres (default 0.1 m), cut to the joint limits.  Only A_i's
capsules are tested, against the scene's obstacles and the floor (support bodies excepted),
as the paper counts "samples that collide with obstacles": self-collision is the planner's
business, and counting it would call a crouch's tucked arms "constrained" in empty space.

The samples are a scrambled Sobol sequence, shifted at random per node (Cranley-Patterson
rotation): a quasi-Monte Carlo estimate of the same fraction, whose error with 256 points is
about that of 1,000 independent uniform samples (the paper's count) on smooth regions, and
never worse than independent sampling's order.  ``samples`` sets the count; ``sobol: false``
gives plain independent samples.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.stats import qmc

from humo.blend.protocols import CollisionChecker, Reporter
from humo.model.skeleton import HumanModel
from humo.motion.metric import travel_weights


def unit_samples(d: int, n: int, rng: np.random.Generator, sobol: bool = True) -> np.ndarray:
    """(n, d) points in [0, 1)^d: scrambled Sobol (n rounded up to a power of two) or uniform."""
    if not sobol:
        return rng.random((n, d))
    m = int(np.ceil(np.log2(max(n, 2))))
    return qmc.Sobol(d, scramble=True, seed=rng).random_base2(m)


def clearance_ratio(model: HumanModel, checker: CollisionChecker, Q: np.ndarray, rng: np.random.Generator, *,
                    samples: int = 256, reach: float = 0.1, sobol: bool = True,
                    support: Sequence[str] = ("lfoot", "rfoot"), chunk: int = 100_000,
                    progress: Reporter | None = None) -> np.ndarray:
    """CLR (N, 5) in [0, 1] for configurations Q (N, 38), components in ``model.components``
    order."""
    Q = np.atleast_2d(np.asarray(Q, float))
    N = len(Q)
    names = list(model.components)
    half = reach / travel_weights(model)
    out = np.zeros((N, len(names)))
    done, total = 0, N * len(names)
    no_pairs = np.zeros(len(model.capsule_body), bool)  # no self-collision pair
    for k, name in enumerate(names):
        idx = np.asarray(model.components[name])
        mask = np.isin(model.capsule_body, model.component_bodies[name])
        U = unit_samples(len(idx), samples, rng, sobol)       # (S, d)
        S = len(U)
        per = max(1, chunk // S)
        for a in range(0, N, per):
            block = Q[a:a + per]
            shift = rng.random((len(block), 1, len(idx)))    # one rotation per node
            u = (U[None] + shift) % 1.0                       # (n, S, d)
            lo = np.maximum(block[:, idx] - half[idx], model.lower[idx])[:, None]
            hi = np.minimum(block[:, idx] + half[idx], model.upper[idx])[:, None]
            X = np.repeat(block[:, None], S, axis=1)          # (n, S, 38)
            X[..., idx] = lo + u * (hi - lo)
            hit = np.asarray(checker.in_collision(X.reshape(-1, X.shape[-1]), support=tuple(support),
                                                  capsules=mask, pairs=no_pairs), bool)
            out[a:a + per, k] = 1.0 - hit.reshape(len(block), S).mean(axis=1)
            done += len(block)
            if progress is not None:
                progress.update(done, total, f"CLR {name}")
    return out
