"""Collision setup on a generated building site (issue 17, part 1): a 200 m x 200 m layout of
100 buildings (open boxes: walls and roof, no floor, so not watertight), about 1 M
triangles in one PLY mesh, and a walk of 16 m along a 2.4 m wide street between them.
Targets: cold setup <= 10 s, peak memory < 2 GB, cache <= 50 MB.  With ``--scene`` another
scene file is measured the same way (Walk & Bend: cold setup <= 2 s).

    .venv/bin/python benchmarks/bench_site.py [--scene scenes/walk_bend.yaml] [--json OUT]

Each measurement runs in a fresh process (so that peak memory is its own): scene load,
collision setup with an empty cache (cold), then again from the cache (warm).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PITCH = 20.0      # [m] building grid
GAP = 2.4         # [m] street width
GRID = 10         # buildings per side


def _open_box(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit box [-0.5, 0.5]^2 x [0, 1] without its bottom: 5 faces, each an n x n grid of
    quads.  Returns (vertices (V, 3), faces (F, 3)), faces facing out."""
    u = np.linspace(-0.5, 0.5, n + 1)
    a, b = np.meshgrid(u, u, indexing="ij")
    a, b = a.ravel(), b.ravel()
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v0 = (i * (n + 1) + j).ravel()
    quads = np.stack([v0, v0 + n + 1, v0 + n + 2, v0 + 1], 1)
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    half = np.full_like(a, 0.5)
    sides = [np.stack([a, b, half + 0.5], 1),                 # roof (z = 1)
             np.stack([half, a, b + 0.5], 1), np.stack([-half, a, b + 0.5], 1),
             np.stack([a, half, b + 0.5], 1), np.stack([a, -half, b + 0.5], 1)]
    V = np.concatenate(sides)
    F = np.concatenate([tri + k * len(a) for k in range(5)])
    return V, F


def make_site(folder: Path, per_face: int = 32, seed: int = 0) -> Path:
    """Write ``site.ply`` and ``site.yaml`` into ``folder``; returns the YAML's path."""
    import trimesh

    rng = np.random.default_rng(seed)
    V, F = _open_box(per_face)
    c = (np.arange(GRID) - (GRID - 1) / 2) * PITCH          # centres: a street at y = 0
    cx, cy = (x.ravel() for x in np.meshgrid(c, c, indexing="ij"))
    height = rng.uniform(6.0, 30.0, len(cx))
    size = np.stack([np.full(len(cx), PITCH - GAP), np.full(len(cx), PITCH - GAP), height], 1)
    verts = (V[None] * size[:, None] + np.stack([cx, cy, np.zeros(len(cx))], 1)[:, None]).reshape(-1, 3)
    faces = (F[None] + (np.arange(len(cx)) * len(V))[:, None, None]).reshape(-1, 3)
    trimesh.Trimesh(verts, faces, process=False).export(folder / "site.ply")
    x = PITCH / 2 - 1.5
    (folder / "site.yaml").write_text(f"""\
name: site
description: a walk along a {GAP} m street between {len(cx)} buildings (bench_site.py)
bounds: {{lo: [{-x}, -0.2, 0.55], hi: [{x}, 0.2, 1.1]}}
locomotion: walk
obstacles:
  - {{name: site, type: mesh, file: site.ply}}
start: {{posture: stand, root: {{x: {-x + 0.5}, y: 0}}}}
goal: {{posture: stand, root: {{x: {x - 0.5}, y: 0}}}}
""")
    return folder / "site.yaml"


_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from humo import model, scene
from humo.collision import Checker
sc = scene.load(sys.argv[1]); m = sc.model(model.load())
t1 = time.perf_counter()
c1 = time.process_time()
ch = Checker(sc, m)
c2 = time.process_time()
free = ch.in_collision(sc.start[None])[0], ch.in_collision(sc.goal[None])[0]
import humo
print(json.dumps({"humo": humo.__file__, "triangles": sc.triangle_count(), "load": t1 - t0, "setup": ch.build_seconds, "setup_cpu": c2 - c1,
                  "field": list(ch.field.shape), "h": ch.field.h, "cached": bool(ch.field.cached),
                  "start_goal_hit": [bool(x) for x in free],
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def measure(scene_path: Path, cache: Path, root: Path = ROOT) -> dict:
    """One fresh process: load ``scene_path`` and set up its checker with humo from ``root``."""
    env = {**os.environ, "HUMO_CACHE": str(cache), "PYTHONPATH": str(root)}
    # cwd: the cache's folder, not this checkout (python -c puts the working directory first)
    run = subprocess.run([sys.executable, "-c", _CHILD, str(scene_path)], env=env, capture_output=True, text=True,
                         cwd=cache.parent)
    if run.returncode:
        raise SystemExit(f"{scene_path}: {run.stderr.strip().splitlines()[-1] if run.stderr.strip() else run.returncode}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", type=Path, help="measure this scene instead of the generated site")
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument("--root", type=Path, default=ROOT,
                    help="the folder holding the humo package to time (an earlier commit: "
                         "git archive COMMIT humo | tar -x -C OLD)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = args.scene.resolve() if args.scene else make_site(tmp)
        cache = tmp / "cache"
        cold = measure(path, cache, args.root)
        warm = measure(path, cache, args.root)
        mb = sum(f.stat().st_size for f in cache.rglob("*") if f.is_file()) / 2**20
    res = {"scene": str(args.scene or "generated site"), "cold": cold, "warm": warm, "cache_mb": mb}
    print(f"{res['scene']}: {cold['triangles']:,} triangles; load {cold['load']:.2f} s; collision setup cold "
          f"{cold['setup']:.2f} s ({cold['setup_cpu']:.2f} s CPU, peak {cold['peak_mb']:,.0f} MB), warm {warm['setup']:.2f} s "
          f"(peak {warm['peak_mb']:,.0f} MB); field {'x'.join(map(str, cold['field']))} h = {cold['h'] * 1e3:.1f} mm; "
          f"cache {mb:.1f} MB; start/goal in collision: {cold['start_goal_hit']}")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
