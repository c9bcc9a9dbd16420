"""Triangle budget for exported scenes: obstacle meshes above it are decimated so a glTF
viewer loads the file quickly.

The budget is shared between the obstacles by one cap on the triangles per mesh.  Quadric
decimation (``fast-simplification``, through trimesh) keeps the shape best; without that
package a vertex-clustering fallback (merge vertices on a grid whose cell is found by
bisection) stays within the budget too, only coarser.
"""
from __future__ import annotations

import logging

import numpy as np
import trimesh

log = logging.getLogger(__name__)

#: Triangles of all obstacles together in an exported glTF file.  The paper's largest scene
#: (Walk & Bend) has 372,609; 100,000 triangles are ~3.6 MB of glTF and open at once in any
#: viewer, and keep furniture and car shapes recognisable.
TRIANGLE_BUDGET = 100_000


def split_budget(face_counts: np.ndarray, budget: int = TRIANGLE_BUDGET) -> np.ndarray:
    """Per-mesh triangle limits (n,) for meshes of ``face_counts`` (n,) that sum to at most
    ``budget``: one cap for all meshes, the largest that fits ("water filling"), so small
    meshes (a table top, a box) stay intact and only the big ones are decimated."""
    counts = np.asarray(face_counts, dtype=int)
    if counts.sum() <= budget:
        return counts.copy()
    lo, hi = 0, int(counts.max())  # sum(min(counts, lo)) <= budget < sum(min(counts, hi))
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if np.minimum(counts, mid).sum() <= budget:
            lo = mid
        else:
            hi = mid
    return np.minimum(counts, lo)


def decimate(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """``mesh`` with at most ``max_faces`` triangles (the mesh itself when it has fewer)."""
    if len(mesh.faces) <= max_faces:
        return mesh
    try:
        out = mesh.simplify_quadric_decimation(face_count=int(max_faces))
        if 0 < len(out.faces) <= max_faces:
            return out
        log.debug("quadric decimation gave %d faces for a limit of %d; clustering instead", len(out.faces), max_faces)
    except ImportError:
        log.info("fast-simplification is not installed: decimating by vertex clustering")
    return cluster_decimate(mesh, max_faces)


def cluster_decimate(mesh: trimesh.Trimesh, max_faces: int, iterations: int = 16) -> trimesh.Trimesh:
    """Vertex clustering: snap vertices to a grid, merge those in a cell (at their mean), drop
    triangles that collapse.  The cell is the smallest (by bisection) that meets the limit."""
    V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    lo_corner = V.min(axis=0)
    extent = float(np.max(V.max(axis=0) - lo_corner)) or 1.0

    def cluster(cell: float):
        k = np.floor((V - lo_corner) / cell).astype(np.int64)
        dims = k.max(axis=0) + 1
        _, inv = np.unique((k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2], return_inverse=True)
        inv = inv.reshape(-1)
        f = inv[F]
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        s = np.sort(f, axis=1)  # a triangle and its duplicates (any winding) share this key
        n = np.int64(inv.max() + 1)
        _, first = np.unique((s[:, 0] * n + s[:, 1]) * n + s[:, 2], return_index=True)
        return inv, f[np.sort(first)]

    lo, hi = extent * 1e-6, extent  # cell sizes: too fine / surely coarse enough
    best = None
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        inv, faces = cluster(mid)
        if len(faces) <= max_faces:
            hi, best = mid, (inv, faces)
        else:
            lo = mid
    if best is None:
        best = cluster(hi)
    inv, faces = best
    n = inv.max() + 1
    verts = np.zeros((n, 3))
    np.add.at(verts, inv, V)
    verts /= np.bincount(inv, minlength=n)[:, None]
    out = trimesh.Trimesh(verts, faces, process=False)
    out.remove_unreferenced_vertices()
    return out
