"""Helpers shared by tests (importable because pytest puts tests/ on sys.path)."""
from __future__ import annotations

import numpy as np


def random_configurations(model, rng, n: int, spread: float = 1.0) -> np.ndarray:
    """n configurations uniformly inside the joint limits (root within 2 m, |angles| <= 2)."""
    lo = np.maximum(model.lower, -2.0)
    hi = np.minimum(model.upper, 2.0)
    mid = 0.5 * (lo + hi)
    return mid + spread * (rng.uniform(lo, hi, size=(n, model.dof)) - mid)


class FloorOnlyChecker:
    """A collision checker for planner unit tests that need no obstacles: a capsule collides
    only when it dips below the floor (support bodies excepted).  The real checker is
    ``humo.collision.Checker``; tests of real scenes use it."""

    resolution = 0.02

    def __init__(self, model, floor: float = 0.0, tol: float = 0.005):
        self.model, self.floor, self.tol = model, floor, tol

    def in_collision(self, Q, support=None, capsules=None, margin=0.0, pairs="any"):
        from humo import kinematics as kin

        Q = np.atleast_2d(Q)
        p0, p1, r = kin.capsules(self.model, Q)
        low = np.minimum(p0[..., 2], p1[..., 2]) - r - margin  # (N, C)
        exempt = np.isin(self.model.capsule_body, [self.model.contacts[s][0] for s in (support or ())])
        test = ~exempt if capsules is None else (~exempt & capsules)
        return np.any((low < self.floor - self.tol) & test, axis=-1)

    def explain(self, q):
        return []


def coal_bvh(mesh):
    """A coal BVH (OBBRSS) of a trimesh: the exact-distance reference of the collision tests."""
    import coal

    b = coal.BVHModelOBBRSS()
    b.beginModel(len(mesh.faces), len(mesh.vertices))
    b.addVertices(np.asarray(mesh.vertices, float))
    b.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
    b.endModel()
    return b
