"""Inside tests for the solid (watertight) obstacles, with Embree rays.

A point is inside when the winding number of the solid parts around it is positive: cast a
ray, and add +1 for every triangle it leaves through (normal along the ray) and -1 for every
one it enters through.  Unlike ray parity this is right for unions of overlapping closed
parts (the composites are built that way).  Obstacles that are not watertight are surfaces:
they have no inside, and only touching their triangles counts as a collision.
"""
from __future__ import annotations

import hashlib
import logging

import numpy as np
import trimesh

log = logging.getLogger(__name__)

# A direction off every axis and diagonal: a ray along it rarely grazes an edge or vertex of
# the axis-aligned tessellations the scenes are made of.
_DIR = np.array([0.0123456789, 0.0234567891, 1.0])
_DIR = _DIR / np.linalg.norm(_DIR)


class Solids:
    """The union of the watertight obstacles' closed parts.

    ``mesh``: every obstacle triangle in one mesh (its Embree scene ``rays`` is shared with
    the checker); ``part`` (T,) int: the closed part each triangle belongs to, -1 for the
    triangles of surface (not watertight) obstacles, which have no inside.

    Windings are counted per part and a point is inside when any part's winding is
    positive.  A ray's crossings with one closed part always pair up, whereas two parts of
    a union may share a coplanar face, where a multiple-hit ray query can report only one
    of the two hits; counting per part keeps such a miss from leaking into other parts.
    """

    def __init__(self, mesh: trimesh.Trimesh, rays, part: np.ndarray):
        self.mesh = mesh
        self._rays = rays
        self.part = np.asarray(part, np.int32)
        self.solid = self.part >= 0
        self.n_parts = int(self.part.max()) + 1 if self.solid.any() else 0
        v = np.asarray(mesh.vertices)
        if not self.solid.all():  # vertices[faces], not mesh.triangles (which trimesh would cache)
            v = v[np.asarray(mesh.faces)[self.solid]].reshape(-1, 3)
        self.bounds = (v.min(0), v.max(0))
        self._normals = np.asarray(mesh.face_normals)

    def digest(self) -> str:
        h = hashlib.sha256()
        h.update(np.ascontiguousarray(self.mesh.vertices, float))  # buffers: no bytes copies
        h.update(np.ascontiguousarray(self.mesh.faces, np.int64))
        h.update(self.part.tobytes())
        return h.hexdigest()

    def _crossings(self, origins: np.ndarray, direction: np.ndarray):
        """Crossings of solid parts by rays from origins: location (H, 3), ray (H,), part
        (H,), winding step (H,) (+1 leaving a part, -1 entering it).

        The rays run to infinity, so each closed part's steps along a ray sum to zero
        unless a hit was lost on a face shared with another part; the (ray, part) pairs
        where that happened are cast again against that part alone."""
        dirs = np.broadcast_to(direction, origins.shape)
        loc, ray, tri = self._rays.intersects_location(origins, dirs, multiple_hits=True)
        keep = self.solid[tri]
        loc, ray, tri = loc[keep], ray[keep], tri[keep]
        part = self.part[tri]
        step = np.sign(self._normals[tri] @ direction).astype(np.int64)
        return self._repair(origins, direction, loc, ray, part, step)

    def _repair(self, origins, direction, loc, ray, part, step):
        if len(ray) == 0:
            return loc, ray, part, step
        key, inv = np.unique(ray * self.n_parts + part, return_inverse=True)
        total = np.bincount(inv, weights=step, minlength=len(key))
        bad = np.abs(total) > 0.5
        if not bad.any():
            return loc, ray, part, step
        drop = bad[inv]
        out = [(loc[~drop], ray[~drop], part[~drop], step[~drop])]
        bad_ray, bad_part = key[bad] // self.n_parts, key[bad] % self.n_parts
        for p in np.unique(bad_part):
            rays = bad_ray[bad_part == p]
            l2, r2, t2 = self._part_rays(p).intersects_location(origins[rays], np.broadcast_to(direction, (len(rays), 3)),
                                                                 multiple_hits=True)
            # The normals of the mesh that part's Embree scene was built on (the same
            # submesh): building another submesh per repair would copy the part again.
            normals = self._part_rays(p).mesh.face_normals
            out.append((l2, rays[r2], np.full(len(r2), p), np.sign(normals[t2] @ direction).astype(np.int64)))
        return tuple(np.concatenate(x) for x in zip(*out))

    def _part_mesh(self, p: int) -> trimesh.Trimesh:
        faces = np.flatnonzero(self.part == p)
        return self.mesh.submesh([faces], append=True)

    def _part_rays(self, p: int):
        """An Embree scene of part p alone, built on first need."""
        cache = self.__dict__.setdefault("_parts", {})
        if p not in cache:
            from trimesh.ray.ray_pyembree import RayMeshIntersector

            log.info("solid part %d has faces shared with another part: casting against it alone", p)
            cache[p] = RayMeshIntersector(self._part_mesh(p))
        return cache[p]

    def points_inside(self, P: np.ndarray) -> np.ndarray:
        """(M, 3) -> (M,) bool: inside some solid obstacle."""
        P = np.asarray(P, float).reshape(-1, 3)
        out = np.zeros(len(P), bool)
        lo, hi = self.bounds
        cand = np.flatnonzero(np.all((P >= lo) & (P <= hi), axis=1))
        if len(cand) == 0:
            return out
        _, ray, part, step = self._crossings(P[cand], _DIR)
        # A ray from a point inside a part leaves it once more than it enters it.
        key, inv = np.unique(ray * self.n_parts + part, return_inverse=True)
        wind = np.bincount(inv, weights=step, minlength=len(key))
        out[cand[np.unique(key[wind > 0.5] // self.n_parts)]] = True
        return out

    def column_inside(self, x: np.ndarray, y: np.ndarray, z0: float, nz: int, h: float) -> np.ndarray:
        """Inside flags of the points (x_i, y_i, z0 + k h), k < nz: (M,) x (M,) -> (M, nz).

        One +z ray per column from below the solids; per part, the winding number at height
        z is minus the sum of the steps of that part's crossings below z."""
        lo, hi = self.bounds
        start = min(z0, lo[2]) - 1.0
        # Nudge the columns off the tessellation's vertex lattice (a ray through an edge can
        # be counted twice or not at all); the shift is far below the voxel size.
        jitter = h * np.array([1.3e-3, 2.9e-3])
        origins = np.stack([x + jitter[0], y + jitter[1], np.full(len(x), start)], axis=1)
        up = np.array([0.0, 0.0, 1.0])
        loc, ray, part, step = self._crossings(origins, up)
        out = np.zeros((len(x), nz), bool)
        k = np.clip(np.ceil((loc[:, 2] - z0) / h).astype(np.int64), 0, nz)  # first centre above
        order = np.argsort(part, kind="stable")
        bounds = np.searchsorted(part[order], np.arange(self.n_parts + 1))
        for p in range(self.n_parts):  # parts are tens: a loop over them is fine
            sel = order[bounds[p]:bounds[p + 1]]
            if len(sel) == 0:
                continue
            cols, local = np.unique(ray[sel], return_inverse=True)
            k0, k1 = int(k[sel].min()), int(k[sel].max())
            W = np.zeros((len(cols), k1 - k0 + 1), np.int64)
            np.add.at(W, (local, k[sel] - k0), -step[sel])
            inside = np.cumsum(W, axis=1) > 0
            span = min(k1, nz) - k0
            if span > 0:
                out[cols, k0:k0 + span] |= inside[:, :span]
        return out
