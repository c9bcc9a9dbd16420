"""Inside tests for the solid (watertight) obstacles, with Embree rays.

A point is inside when the winding number of the solid parts around it is positive: cast a
ray, and add +1 for every triangle it leaves through (normal along the ray) and -1 for every
one it enters through.  Unlike ray parity this is right for unions of overlapping closed
parts (the composites are built that way).  Obstacles that are not watertight are surfaces:
they have no inside, and only touching their triangles counts as a collision.
"""
from __future__ import annotations

import hashlib

import numpy as np
import trimesh

# A direction off every axis and diagonal: a ray along it rarely grazes an edge or vertex of
# the axis-aligned tessellations the scenes are made of.
_DIR = np.array([0.0123456789, 0.0234567891, 1.0])
_DIR = _DIR / np.linalg.norm(_DIR)


class Solids:
    """The union of the watertight obstacles' closed parts.

    ``mesh``: every obstacle triangle in one mesh (its Embree scene ``rays`` is shared with
    the checker); ``solid`` (T,) bool marks the triangles of watertight obstacles, the only
    ones that count in a winding number."""

    def __init__(self, mesh: trimesh.Trimesh, rays, solid: np.ndarray):
        self.mesh = mesh
        self._rays = rays
        self.solid = np.asarray(solid, bool)
        v = np.asarray(mesh.vertices) if self.solid.all() else np.asarray(mesh.triangles)[self.solid].reshape(-1, 3)
        self.bounds = (v.min(0), v.max(0))
        self._normals = np.asarray(mesh.face_normals)

    def digest(self) -> str:
        h = hashlib.sha256()
        h.update(np.ascontiguousarray(self.mesh.vertices, float).tobytes())
        h.update(np.ascontiguousarray(self.mesh.faces, np.int64).tobytes())
        h.update(self.solid.tobytes())
        return h.hexdigest()

    def _crossings(self, origins: np.ndarray, direction: np.ndarray):
        """(hit location (H, 3), ray index (H,), winding step (H,)) for rays from origins."""
        dirs = np.broadcast_to(direction, origins.shape)
        loc, ray, tri = self._rays.intersects_location(origins, dirs, multiple_hits=True)
        step = np.sign(self._normals[tri] @ direction).astype(np.int64)  # leaving: +1
        step[~self.solid[tri]] = 0  # surfaces have no inside
        return loc, ray, step

    def points_inside(self, P: np.ndarray) -> np.ndarray:
        """(M, 3) -> (M,) bool: inside some solid obstacle."""
        P = np.asarray(P, float).reshape(-1, 3)
        out = np.zeros(len(P), bool)
        lo, hi = self.bounds
        cand = np.flatnonzero(np.all((P >= lo) & (P <= hi), axis=1))
        if len(cand) == 0:
            return out
        _, ray, step = self._crossings(P[cand], _DIR)
        wind = np.zeros(len(cand), np.int64)
        np.add.at(wind, ray, step)  # a ray from an inside point leaves once more than it enters
        out[cand] = wind > 0
        return out

    def column_inside(self, x: np.ndarray, y: np.ndarray, z0: float, nz: int, h: float) -> np.ndarray:
        """Inside flags of the points (x_i, y_i, z0 + k h), k < nz: (M,) x (M,) -> (M, nz).

        One +z ray per column from below the solids; the winding number at height z is minus
        the sum of the steps of the crossings below z."""
        lo, hi = self.bounds
        start = min(z0, lo[2]) - 1.0
        # Nudge the columns off the tessellation's vertex lattice (a ray through an edge can
        # be counted twice or not at all); the shift is far below the voxel size.
        jitter = h * np.array([1.3e-3, 2.9e-3])
        origins = np.stack([x + jitter[0], y + jitter[1], np.full(len(x), start)], axis=1)
        up = np.array([0.0, 0.0, 1.0])
        loc, ray, step = self._crossings(origins, up)
        W = np.zeros((len(x), nz + 1), np.int64)
        k = np.clip(np.ceil((loc[:, 2] - z0) / h).astype(np.int64), 0, nz)  # first centre above
        np.add.at(W, (ray, k), -step)
        return np.cumsum(W, axis=1)[:, :nz] > 0
