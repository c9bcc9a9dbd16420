"""Obstacle meshes generated from parameters: primitives and the benchmarks' composites.

Every generator returns a list of *parts*, each a closed (watertight, outward-oriented)
``trimesh.Trimesh`` in the obstacle's local frame (metres).  A composite (table, shelf, car,
...) is a union of overlapping closed parts; the checker's inside test counts signed ray
crossings (a winding number), which is right for such unions, where a parity test is not.

Local frames: z up, the obstacle stands on z = 0 unless said otherwise, x is its depth
direction and y its width (a table's top spans x and y).  ``detail`` parameters set the
tessellation, and so the triangle counts of Table 1.
"""
from __future__ import annotations

import numpy as np
import trimesh


# -- primitives ----------------------------------------------------------------------------
def box(size, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    """Axis-aligned box of ``size`` (3,) [m] centred at ``center``; 12 triangles."""
    m = trimesh.creation.box(extents=np.asarray(size, float))
    m.apply_translation(center)
    return m


def rounded_box(size, radius: float, center=(0.0, 0.0, 0.0), detail: int = 4, flat: int = 1) -> trimesh.Trimesh:
    """Box of outer ``size`` (3,) whose edges and corners are rounded with ``radius`` [m].

    Built from a subdivided cube whose vertices are pushed onto the rounded surface (the
    point ``c + r (v - c) / |v - c|`` with ``c`` the vertex clamped to the inner box), so the
    flat faces stay flat.  ``detail`` grid lines per rounded band, ``flat`` subdivisions of
    each flat span: 6 (2 detail + flat)^2 * 2 triangles.
    """
    size = np.asarray(size, float)
    H = size / 2.0
    r = float(min(radius, H.min() * 0.999))
    inner = H - r
    axes = []
    for k in range(3):
        band = inner[k] + r * np.sin(np.linspace(0.0, np.pi / 2, detail + 1))  # dense at the rim
        mid = np.linspace(-inner[k], inner[k], flat + 1)
        axes.append(np.unique(np.concatenate([-band[::-1], mid, band])))
    verts, faces = [], []
    offset = 0
    for k in range(3):  # faces normal to axis k, at -H and +H
        i, j = (k + 1) % 3, (k + 2) % 3
        u, v = np.meshgrid(axes[i], axes[j], indexing="ij")
        nu, nv = u.shape
        idx = np.arange(nu * nv).reshape(nu, nv)
        a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
        for sign in (-1.0, 1.0):
            P = np.zeros((nu * nv, 3))
            P[:, k] = sign * H[k]
            P[:, i] = u.ravel()
            P[:, j] = v.ravel()
            quads = np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 3)
            if sign < 0:
                quads = quads[:, ::-1]
            verts.append(P)
            faces.append(quads + offset)
            offset += len(P)
    V = np.concatenate(verts)
    F = np.concatenate(faces)
    c = np.clip(V, -inner, inner)
    dv = V - c
    n = np.linalg.norm(dv, axis=1, keepdims=True)
    V = c + r * dv / np.maximum(n, 1e-15)
    m = trimesh.Trimesh(V, F, process=True)  # merges the shared edge vertices
    m.apply_translation(center)
    _fix_orientation(m)
    return m


def cylinder(radius: float, height: float, center=(0.0, 0.0, 0.0), axis: str = "z", sections: int = 24) -> trimesh.Trimesh:
    """Closed cylinder along ``axis`` ("x", "y" or "z"), centred at ``center``."""
    m = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    _orient(m, axis)
    m.apply_translation(center)
    return m


def capsule(radius: float, height: float, center=(0.0, 0.0, 0.0), axis: str = "z", count=(16, 16)) -> trimesh.Trimesh:
    """Capsule whose segment of length ``height`` runs along ``axis``, centred at ``center``."""
    m = trimesh.creation.capsule(height=height, radius=radius, count=list(count))
    m.apply_translation([0.0, 0.0, -height / 2.0])  # trimesh puts the segment on z in [0, h]
    _orient(m, axis)
    m.apply_translation(center)
    return m


def sphere(radius: float, center=(0.0, 0.0, 0.0), subdivisions: int = 3) -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    m.apply_translation(center)
    return m


def frustum(r_bottom: float, r_top: float, height: float, center=(0.0, 0.0, 0.0), sections: int = 32) -> trimesh.Trimesh:
    """Closed truncated cone on z in [-h/2, h/2] (a lamp shade)."""
    profile = np.array([[0.0, -height / 2], [r_bottom, -height / 2], [r_top, height / 2], [0.0, height / 2]])
    m = trimesh.creation.revolve(profile, sections=sections)
    m.apply_translation(center)
    _fix_orientation(m)
    return m


def _orient(m: trimesh.Trimesh, axis: str) -> None:
    if axis == "x":
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    elif axis == "y":
        m.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))


def _fix_orientation(m: trimesh.Trimesh) -> None:
    if m.is_watertight and m.volume < 0:
        m.invert()
    lean(m)  # a composite holds all its parts at once: drop each one's edge arrays now


#: Cached values up to this size stay (flags, the volume); larger ones are per-face arrays.
LEAN_KEEP_BYTES = 4096


def lean(m: trimesh.Trimesh) -> trimesh.Trimesh:
    """``m`` without trimesh's cached per-face and per-edge arrays (triangles, their cross
    products, edges, sorted edges, normals, ...), keeping the small values (watertightness,
    volume).  The checks that fill the cache leave ~400 bytes a triangle behind, 2.4 GB on a
    5.8 M-triangle scene; trimesh recomputes any of them on demand.  Returns ``m``."""
    cache = m._cache.cache
    m._cache.clear(exclude=[k for k, v in cache.items() if getattr(v, "nbytes", 0) <= LEAN_KEEP_BYTES])
    return m


# -- composites ----------------------------------------------------------------------------
def grate(width: float, height: float, bar_radius: float = 0.012, spacing: float = 0.1,
          rail: float = 0.04, depth: float = 0.04, sections: int = 16) -> list[trimesh.Trimesh]:
    """A grate (fence of vertical bars between a bottom and a top rail) in the y-z plane,
    ``width`` along y, standing on z = 0."""
    parts = [box([depth, width, rail], [0, 0, rail / 2]), box([depth, width, rail], [0, 0, height - rail / 2])]
    n = max(2, int(round(width / spacing)) + 1)
    for y in np.linspace(-width / 2 + bar_radius, width / 2 - bar_radius, n):
        parts.append(cylinder(bar_radius, height - 2 * rail + 0.01, [0, y, height / 2], sections=sections))
    return parts


def table(length: float, width: float, height: float, thickness: float = 0.05, edge_radius: float = 0.025,
          leg: float = 0.05, inset: float = 0.06, detail: int = 8, flat: int = 1) -> list[trimesh.Trimesh]:
    """A table: a top of ``length`` (x) by ``width`` (y) whose edges are rounded with
    ``edge_radius`` (a real constraint: the head and hands slide along it), on four legs.
    ``height`` is the top surface's height."""
    top = rounded_box([length, width, thickness], edge_radius, [0, 0, height - thickness / 2], detail=detail, flat=flat)
    parts = [top]
    lx, ly = length / 2 - inset - leg / 2, width / 2 - inset - leg / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(box([leg, leg, height - thickness + 0.005], [sx * lx, sy * ly, (height - thickness) / 2]))
    return parts


def shelf(width: float, depth: float, height: float, boards: int = 4, board: float = 0.02, back: float = 0.01,
          edge_radius: float = 0.008, detail: int = 3) -> list[trimesh.Trimesh]:
    """A bookshelf open to -x: two side panels, a back panel at +x and ``boards`` evenly
    spaced boards from the bottom to the top, standing on z = 0; ``width`` along y."""
    parts = []
    for sy in (-1, 1):
        parts.append(rounded_box([depth, board, height], edge_radius, [0, sy * (width - board) / 2, height / 2], detail=detail))
    parts.append(box([back, width - 0.004, height], [(depth - back) / 2, 0, height / 2]))  # ends inside the sides
    for z in np.linspace(board / 2, height - board / 2, boards):
        parts.append(rounded_box([depth, width - 2 * board + 0.004, board], edge_radius, [0, 0, z], detail=detail))
    return parts


def chair(seat_height: float = 0.45, seat: float = 0.45, thickness: float = 0.04, back_height: float = 0.45,
          leg_radius: float = 0.018, edge_radius: float = 0.015, detail: int = 6, sections: int = 24) -> list[trimesh.Trimesh]:
    """A chair facing -x: square seat of side ``seat`` whose top is at ``seat_height``, four
    round legs, a backrest at +x."""
    parts = [rounded_box([seat, seat, thickness], edge_radius, [0, 0, seat_height - thickness / 2], detail=detail)]
    o = seat / 2 - leg_radius - 0.01
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(cylinder(leg_radius, seat_height - thickness + 0.01, [sx * o, sy * o, (seat_height - thickness) / 2], sections=sections))
    for sy in (-1, 1):  # back posts, then the backrest
        parts.append(cylinder(leg_radius, back_height, [o, sy * o, seat_height + back_height / 2 - 0.01], sections=sections))
    parts.append(rounded_box([0.03, seat, 0.18], edge_radius, [o, 0, seat_height + back_height - 0.105], detail=detail))  # top below the posts
    return parts


def lamp(height: float = 1.6, base_radius: float = 0.16, pole_radius: float = 0.015, shade_bottom: float = 0.2,
         shade_top: float = 0.12, shade_height: float = 0.25, sections: int = 48) -> list[trimesh.Trimesh]:
    """A floor lamp: a disc base, a pole and a conical shade at the top, standing on z = 0."""
    return [
        cylinder(base_radius, 0.03, [0, 0, 0.015], sections=sections),
        cylinder(pole_radius, height - shade_height / 2 - 0.01, [0, 0, (height - shade_height / 2 + 0.01) / 2], sections=sections // 2),  # starts inside the base
        frustum(shade_bottom, shade_top, shade_height, [0, 0, height - shade_height / 2], sections=sections),
    ]


def car(length: float = 4.2, width: float = 1.75, height: float = 1.45, sill: float = 0.45, roof: float = 0.08,
        door_front: float = -0.15, door_rear: float = 0.75, door_top: float = 1.2, wall: float = 0.06,
        seat_height: float = 0.55, radius: float = 0.05, detail: int = 24, flat: int = 6) -> list[trimesh.Trimesh]:
    """A car body seen from its left side (-y), with a door opening there.

    The body spans x in [-length/2, length/2] (front at -x), y in [-width/2, width/2], z in
    [0, height].  The opening on the -y side runs along x from ``door_front`` to
    ``door_rear`` and in z from ``sill`` to ``door_top``; behind it is the cabin: a floor at
    ``sill``, a seat cushion, and the far wall.  Parts: underbody, hood and boot blocks, the
    roof, pillars around the door, the far side wall, a seat, all rounded boxes (``radius``,
    ``detail``, ``flat`` set the tessellation).
    """
    L, W, Hh = length, width, height
    x0, x1 = -L / 2, L / 2
    cabin_front, cabin_rear = door_front - 0.35, door_rear + 0.45
    rb = lambda lo, hi: rounded_box(np.subtract(hi, lo), radius, np.add(lo, hi) / 2, detail=detail, flat=flat)  # noqa: E731
    parts = [
        rb([x0, -W / 2, 0.12], [x1, W / 2, sill]),                         # underbody up to the sill
        rb([x0, -W / 2, sill - 0.05], [cabin_front, W / 2, 0.95]),          # hood block + dashboard
        rb([cabin_rear, -W / 2, sill - 0.05], [x1, W / 2, 1.0]),            # boot block
        rb([cabin_front - 0.1, -W / 2, Hh - roof], [cabin_rear + 0.1, W / 2, Hh]),  # roof
        rb([cabin_front, -W / 2, sill - 0.05], [door_front, -W / 2 + wall, Hh - roof + 0.03]),  # A pillar + front door part
        rb([door_rear, -W / 2, sill - 0.05], [cabin_rear, -W / 2 + wall, Hh - roof + 0.03]),    # B/C pillar
        rb([door_front - 0.05, -W / 2, door_top], [door_rear + 0.05, -W / 2 + wall, Hh - roof + 0.03]),  # frame above the door
        rb([cabin_front, W / 2 - wall, sill - 0.05], [cabin_rear, W / 2, Hh - roof + 0.03]),    # far side wall
        rb([door_front + 0.05, -W / 2 + wall + 0.1, sill - 0.02], [door_rear - 0.05, W / 2 - wall - 0.1, seat_height]),  # seat cushion
        rb([door_rear - 0.15, -W / 2 + wall + 0.1, sill], [door_rear + 0.05, W / 2 - wall - 0.1, 1.15]),  # seat back
    ]
    for sx in (x0 + 0.7, x1 - 0.7):  # wheels
        for sy in (-W / 2 + 0.12, W / 2 - 0.12):
            parts.append(cylinder(0.32, 0.2, [sx, sy, 0.32], axis="y", sections=detail * 2))
    return parts


GENERATORS = {
    "grate": grate,
    "table": table,
    "shelf": shelf,
    "chair": chair,
    "lamp": lamp,
    "car": car,
}


# -- sizes before building -----------------------------------------------------------------
def _rb_tris(detail: int = 4, flat: int = 1) -> int:
    return 12 * (2 * detail + flat) ** 2


def _grate_bars(width: float, spacing: float) -> int:
    return max(2, int(round(width / spacing)) + 1)


#: Triangle counts (upper bounds) of each generator from its parameters, so that a scene
#: asking for millions of triangles is refused before the memory goes (``detail: 512``).
TRIANGLES = {
    "box": lambda **kw: 12,
    "rounded_box": lambda detail=4, flat=1, **kw: _rb_tris(detail, flat),
    "cylinder": lambda sections=24, **kw: 4 * sections,
    "capsule": lambda count=16, **kw: 2 * count * count,
    "sphere": lambda subdivisions=3, **kw: 20 * 4 ** subdivisions,
    "grate": lambda width, spacing=0.1, sections=16, **kw: 24 + _grate_bars(width, spacing) * 4 * sections,
    "table": lambda detail=8, flat=1, **kw: _rb_tris(detail, flat) + 48,
    "shelf": lambda boards=4, detail=3, **kw: (2 + boards) * _rb_tris(detail, 1) + 12,
    "chair": lambda detail=6, sections=24, **kw: 2 * _rb_tris(detail, 1) + 24 * sections,
    "lamp": lambda sections=48, **kw: 4 * sections + 4 * (sections // 2) + 4 * sections,
    "car": lambda detail=24, flat=6, **kw: 10 * _rb_tris(detail, flat) + 32 * detail,
}

#: Composite parameters that are positions, not lengths (may be zero or negative).
POSITIONS = {"car": ("door_front", "door_rear")}
