"""The checker against an independent exact reference: coal (hpp-fcl, shipped with
Pinocchio) capsule-vs-BVH collision and distance, a generalised-winding-number inside test
for the solid obstacles, coal capsule-capsule tests for self-collision and the plain floor
rule.  On 2,000 configurations per benchmark scene, most of them near surfaces: no colliding
configuration may be reported free, none free reported colliding, and clearance must match
coal's distance within the documented tolerance."""
from __future__ import annotations

import coal
import numpy as np
import pytest

from humo import kinematics as kin

N_CONFIGS = 2000
TOLERANCE = 0.005  # [m] the documented clearance tolerance (the checker is exact; this is the bound)


def _bvh(mesh):
    b = coal.BVHModelOBBRSS()
    b.beginModel(len(mesh.faces), len(mesh.vertices))
    b.addVertices(np.asarray(mesh.vertices, float))
    b.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
    b.endModel()
    return b


def _frame(a, b):
    d = b - a
    L = float(np.linalg.norm(d))
    if L < 1e-12:
        return np.eye(3), L
    z = d / L
    t = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(t, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], 1), L


def winding(tris: np.ndarray, p: np.ndarray) -> float:
    """Generalised winding number of closed triangles (T, 3, 3) around p (Van Oosterom and
    Strackee's solid angle): 1 inside, 0 outside."""
    a, b, c = (tris[:, i] - p for i in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
           + np.einsum("ij,ij->i", c, a) * lb)
    return float(np.arctan2(num, den).sum() / (2.0 * np.pi))


class Reference:
    def __init__(self, scene, model, pairs):
        self.scene, self.model, self.pairs = scene, model, pairs
        self.bvh = [_bvh(o.mesh) for o in scene.obstacles]
        self.box = [o.mesh.bounds for o in scene.obstacles]
        self.parts = [[(np.asarray(p.triangles), p.bounds) for p in o.parts] if o.watertight else [] for o in scene.obstacles]
        self.I = coal.Transform3s()
        self._shapes = {}

    def _capsule(self, a, b, r):
        R, L = _frame(a, b)
        key = (round(float(r), 9), round(L, 9))
        if key not in self._shapes:
            self._shapes[key] = coal.Capsule(r, L)
        return self._shapes[key], coal.Transform3s(R, 0.5 * (a + b))

    def _inside(self, k, p) -> bool:
        return any(np.all(p >= lo) and np.all(p <= hi) and winding(t, p) > 0.5 for t, (lo, hi) in self.parts[k])

    def _box_gap(self, a, b, r, k):
        lo, hi = self.box[k]
        g = np.maximum(np.maximum(lo - np.maximum(a, b), np.minimum(a, b) - hi), 0.0)
        return float(np.linalg.norm(g)) - r

    def obstacle_hit(self, A, B, r) -> bool:
        """A, B (C, 3) capsule end points of one configuration."""
        lo = np.stack([b[0] for b in self.box])  # (K, 3): cull by boxes in one numpy pass
        hi = np.stack([b[1] for b in self.box])
        g = np.maximum(np.maximum(lo[None] - np.maximum(A, B)[:, None], np.minimum(A, B)[:, None] - hi[None]), 0.0)
        near = np.linalg.norm(g, axis=-1) <= r[:, None]
        for c, k in zip(*np.nonzero(near)):
            cap, T = self._capsule(A[c], B[c], r[c])
            if coal.collide(cap, T, self.bvh[k], self.I, coal.CollisionRequest(), coal.CollisionResult()):
                return True
            if self._inside(k, A[c]):
                return True
        return False

    def self_hit(self, A, B, r) -> bool:
        shapes = [self._capsule(A[c], B[c], r[c]) for c in range(len(r))]
        for i, j in self.pairs:
            (ci, Ti), (cj, Tj) = shapes[i], shapes[j]
            if coal.collide(ci, Ti, cj, Tj, coal.CollisionRequest(), coal.CollisionResult()):
                return True
        return False

    def clearance(self, A, B, r) -> float:
        """Min over capsules and obstacles of coal's distance, visiting pairs by box distance."""
        gaps = sorted((self._box_gap(A[c], B[c], r[c], k), c, k) for c in range(len(r)) for k in range(len(self.bvh)))
        best = np.inf
        for gap, c, k in gaps:
            if gap > best:
                break
            cap, T = self._capsule(A[c], B[c], r[c])
            best = min(best, coal.distance(cap, T, self.bvh[k], self.I, coal.DistanceRequest(), coal.DistanceResult()))
        return best


@pytest.mark.slow
@pytest.mark.parametrize("name", ["picking", "placing", "walk_bend", "more_bending"])
def test_checker_matches_coal(name, scene_checker, near_configs):
    sc, m, ch = scene_checker(name)
    rng = np.random.default_rng(7)
    Q = near_configs(sc, m, rng, N_CONFIGS)
    mine = ch.in_collision(Q)
    clr = ch.clearance(Q)
    A, B, r = kin.capsules(m, Q)
    ref = Reference(sc, m, ch.body.pairs)
    sup = ch.body.support_capsules(m, sc.start_support)
    floor = ((np.minimum(A[..., 2], B[..., 2]) - r)[:, ~sup] < sc.floor_z).any(1)
    obst = np.array([ref.obstacle_hit(A[n], B[n], r) for n in range(len(Q))])
    # Self-collision decides the answer only where neither the floor nor an obstacle does.
    selfc = np.zeros(len(Q), bool)
    for n in np.flatnonzero(~floor & ~obst):
        selfc[n] = ref.self_hit(A[n], B[n], r)
    expected = floor | obst | selfc
    missed = np.flatnonzero(expected & ~mine)
    assert len(missed) == 0, f"{len(missed)} colliding configurations reported free, e.g. {missed[:5]}"
    extra = np.flatnonzero(mine & ~expected)
    assert len(extra) == 0, f"{len(extra)} free configurations reported colliding, e.g. {extra[:5]}"
    # Enough of each kind for the test to mean something.
    assert 0.1 < obst.mean() < 0.9 and (~expected).sum() > 100
    # Clearance: negative exactly where an obstacle is hit; equal to coal's distance otherwise.
    assert np.all((clr < 0) == obst)
    free = np.flatnonzero(~obst)
    ref_clr = np.array([ref.clearance(A[n], B[n], r) for n in free])
    err = np.abs(clr[free] - ref_clr)
    assert err.max() <= TOLERANCE, f"clearance off by {err.max() * 1000:.2f} mm"
    near = ref_clr < 0.05
    assert near.sum() > 50  # many within 5 cm of a surface
