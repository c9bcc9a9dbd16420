"""Memory of a loaded scene: no trimesh cache of per-face arrays is left on its meshes, a
composite's parts share the obstacle's arrays, and loading Walk & Bend stays within a bound
per triangle (tracemalloc; before the lean load it held ~540 and peaked at ~590 bytes a
triangle, 5.8 M triangles then held 3 GB)."""
from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.scene import primitives as prim

SCENES = Path(__file__).resolve().parents[2] / "scenes"
#: Bytes a triangle: the obstacle holds float64 vertices (~12) and int64 faces (24) once,
#: about 70 in all with the parts' own bookkeeping; the bounds leave room for numpy's and
#: trimesh's small objects, well below what a kept cache costs (~400).
HELD_PER_TRIANGLE = 120
PEAK_PER_TRIANGLE = 200


@pytest.fixture(scope="module")
def scenes(model):
    return {p.stem: scene_mod.load(p, model) for p in sorted(SCENES.glob("*.yaml"))}


def _big_cached(mesh) -> list[str]:
    return [k for k, v in mesh._cache.cache.items() if getattr(v, "nbytes", 0) > prim.LEAN_KEEP_BYTES]


def test_loaded_meshes_keep_no_per_face_cache(scenes):
    for name, sc in scenes.items():
        for o in sc.obstacles:
            for m in (o.mesh,) + o.parts:
                assert not _big_cached(m), f"{name}/{o.name} keeps {_big_cached(m)}"


def test_parts_are_views_of_the_obstacle(scenes):
    car = scenes["walk_bend"].obstacle("car")
    assert car.watertight and len(car.parts) > 1
    tris = car.mesh.vertices[car.mesh.faces]
    f0 = 0
    for p in car.parts:
        assert np.shares_memory(p.faces, car.mesh.faces) and np.shares_memory(p.vertices, car.mesh.vertices)
        t = p.vertices[p.faces]
        np.testing.assert_array_equal(t, tris[f0:f0 + len(p.faces)])  # the parts concatenate to the mesh
        np.testing.assert_array_equal(p.bounds, [t.reshape(-1, 3).min(0), t.reshape(-1, 3).max(0)])
        assert p.is_watertight and p.is_winding_consistent and p.volume > 0
        f0 += len(p.faces)
    assert f0 == len(car.mesh.faces)


def test_lean_keeps_the_small_values():
    m = prim.rounded_box([1.0, 0.5, 0.3], 0.05, detail=6, flat=2)
    assert m.is_watertight and m.volume > 0
    assert "is_watertight" in m._cache.cache and not _big_cached(m)
    assert prim.lean(m) is m


def test_loading_walk_bend_stays_within_a_bound_per_triangle(model):
    path = SCENES / "walk_bend.yaml"
    scene_mod.load(path, model)  # imports and the model's caches, outside the measure
    tracemalloc.start()
    try:
        sc = scene_mod.load(path, model)
        held, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    n = sc.triangle_count()
    assert held / n < HELD_PER_TRIANGLE, f"held {held / n:.0f} bytes a triangle"
    assert peak / n < PEAK_PER_TRIANGLE, f"peak {peak / n:.0f} bytes a triangle"
