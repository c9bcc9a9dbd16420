"""benchmarks/bench_site.py's generated site: 100 open-box buildings on a 20 m grid, a 2.4 m
street along y = 0, 2 n^2 triangles per face, not watertight; its scene loads and its start
and goal stand free in the street."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_site  # noqa: E402

from humo import scene as scene_mod  # noqa: E402


def test_the_site_is_what_its_docstring_says(tmp_path, model):
    path = bench_site.make_site(tmp_path, per_face=2)
    sc = scene_mod.load(path, model)
    (ob,) = sc.obstacles
    assert sc.triangle_count() == 100 * 5 * 2 * 2**2 and not ob.watertight
    assert np.allclose(ob.mesh.bounds[:, :2], [[-98.8, -98.8], [98.8, 98.8]])
    v = ob.mesh.vertices
    street = v[np.abs(v[:, 0]) < 8.5]
    assert abs(np.abs(street[:, 1]).min() - 1.2) < 1e-6  # the walls 1.2 m either side of the walk (PLY: float32)
    assert sc.locomotion == "walk" and sc.goal[0] - sc.start[0] == 16.0
    V, F = bench_site._open_box(3)
    assert len(F) == 5 * 2 * 9 and np.allclose(V.min(0), [-0.5, -0.5, 0]) and np.allclose(V.max(0), [0.5, 0.5, 1])
