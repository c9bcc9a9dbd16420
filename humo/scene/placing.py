"""Placing real-world meshes: units, up axis, crop box and a floor taken from a mesh.

CAD exports come in millimetres or inches, game and architecture meshes are y-up, scans
carry their own floor and whole buildings reach far beyond the task.  These are pure
functions over trimesh meshes and plain arrays; :mod:`humo.scene.loader` reads the YAML
keys (``units``, ``up``, ``crop`` on a mesh obstacle, ``floor: {from_mesh: NAME}``) and
calls them.  Units: metres after :func:`placement`, world z up.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

#: metres per unit of a mesh file
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "ft": 0.3048}
UP_AXES = ("z", "y")
#: A face is horizontal when its unit normal's z is at least this (within about 10 deg: a
#: scan's floor is a little rough).
HORIZONTAL = 0.985
#: [m] the height bins of horizontal faces (a scan's floor is not perfectly flat)
FLOOR_BIN = 0.01
#: A horizontal level is "large" when its area is at least this [m^2] and at least this
#: fraction of the largest level's area.
FLOOR_MIN_AREA = 0.5
FLOOR_MIN_FRACTION = 0.2


def placement(units: str = "m", up: str = "z") -> np.ndarray:
    """(4, 4) transform from a mesh file's frame to humo's metres, z up.

    ``up="y"``: the file's +y becomes +z and its +z becomes -y (a rotation of +90 deg about
    x), so x stays forward.  Applied before the obstacle's ``scale`` and ``pose``."""
    M = np.eye(4)
    if up == "y":
        M[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    elif up != "z":
        raise ValueError(f"up must be one of {', '.join(UP_AXES)}, not {up!r}")
    M[:3, :3] *= UNITS[units]
    return M


def crop(mesh: trimesh.Trimesh, lo: np.ndarray, hi: np.ndarray) -> tuple[trimesh.Trimesh, int]:
    """The faces of ``mesh`` whose bounding box meets the box [lo, hi] (3,) [m] (a face
    that crosses the box is kept whole), and how many were dropped."""
    tri = np.asarray(mesh.triangles)
    keep = np.all((tri.max(1) >= lo) & (tri.min(1) <= hi), axis=1)
    if keep.all():
        return mesh, 0
    out = mesh.submesh([np.flatnonzero(keep)], append=True) if keep.any() else trimesh.Trimesh()
    return out, int((~keep).sum())


@dataclass(frozen=True)
class MeshFloor:
    """A floor found in a mesh: ``height`` [m], the mesh's faces on it (``faces`` (F,)
    int indices), their ``area`` [m^2]."""

    height: float
    faces: np.ndarray
    area: float


def find_floor(mesh: trimesh.Trimesh) -> MeshFloor | None:
    """The lowest large horizontal surface of ``mesh`` (world frame), or None.

    Faces facing up (normal z >= HORIZONTAL) are binned by the height of their centroid
    (FLOOR_BIN); the lowest bin (with its neighbours, so that a level on a bin edge is not
    split) whose area is at least FLOOR_MIN_AREA and FLOOR_MIN_FRACTION of the largest is
    the floor.  Its height is the area-weighted mean of those faces' centroids; ``faces``
    are the up-facing faces with every vertex within FLOOR_BIN of it."""
    n = np.asarray(mesh.face_normals)
    area = np.asarray(mesh.area_faces)
    up = np.flatnonzero(n[:, 2] >= HORIZONTAL)
    if len(up) == 0:
        return None
    tri = np.asarray(mesh.triangles)[up]
    zc = tri[:, :, 2].mean(1)
    b = np.floor(zc / FLOOR_BIN).astype(np.int64)
    keys, inv = np.unique(b, return_inverse=True)
    per = np.bincount(inv, weights=area[up])
    # each bin with its neighbours: a flat floor's faces may straddle one bin edge
    near = per.copy()
    adj = np.searchsorted(keys, keys + 1)
    has = (adj < len(keys)) & (keys[np.minimum(adj, len(keys) - 1)] == keys + 1)
    near[has] += per[adj[has]]
    big = np.flatnonzero(near >= max(FLOOR_MIN_AREA, FLOOR_MIN_FRACTION * near.max()))
    if len(big) == 0:
        return None
    k = big[0]
    sel = (b == keys[k]) | (has[k] & (b == keys[k] + 1))
    height = float(np.average(zc[sel], weights=area[up][sel]))
    on = np.all(np.abs(tri[:, :, 2] - height) <= FLOOR_BIN, axis=1)
    faces = up[on]
    return MeshFloor(height=height, faces=faces, area=float(area[faces].sum()))


def without_faces(mesh: trimesh.Trimesh, faces: np.ndarray) -> trimesh.Trimesh:
    """``mesh`` less ``faces`` (F,) (its unreferenced vertices dropped)."""
    keep = np.ones(len(mesh.faces), bool)
    keep[faces] = False
    return mesh.submesh([np.flatnonzero(keep)], append=True) if keep.any() else trimesh.Trimesh()
