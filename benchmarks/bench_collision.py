"""Collision checking on the Walk & Bend scene (7 obstacles, ~372k triangles in the paper;
365k here): scene build time (target <= 2 s) cold and warm, ``in_collision`` throughput for
10,000 uniform random configurations and for 10,000 near start and goal, mostly within
centimetres of surfaces (target >= 100,000 configurations/s on one core, both), beside coal
(hpp-fcl) on the same batch, measured in the same run; and CLR, the blend criterion
(``humo.blend.clearance.clearance_ratio``, the criteria stage's settings), on as many nodes
near start and goal as one motion's CLR has at most (target: under 1 s, Table 2's CLR column
is 27-31 s).

    .venv/bin/python benchmarks/bench_collision.py [--compare OLD]

``--compare OLD`` also times ``in_collision`` of the humo package in the folder OLD (an
earlier commit: ``git archive COMMIT humo | tar -x -C OLD``), alternating with this one in
fresh processes, so that before and after share the machine's load.

coal does less work than the checker here: only capsule-vs-obstacle tests (a box cull, then
coal.collide per capsule and obstacle, stopping at the first hit), no floor, no
self-collision, no inside test for solids.
"""
from __future__ import annotations

import common  # noqa: F401  (pins one thread before numpy loads)

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SRC = os.environ.get("HUMO_BENCH_SRC")  # set by --compare: the humo package to time
sys.path.insert(0, SRC or str(ROOT))

from humo import model as model_mod  # noqa: E402
from humo import scene as scene_mod  # noqa: E402
from humo.blend import settings as blend_settings  # noqa: E402
from humo.blend.clearance import clearance_ratio  # noqa: E402
from humo.collision import Checker  # noqa: E402
from humo.model.kinematics import capsules_soa, pose_soa  # noqa: E402

N = 10_000


def random_batch(scene, model, rng, n):
    lo, hi = np.maximum(model.lower, -2.0), np.minimum(model.upper, 2.0)
    Q = rng.uniform(lo, hi, (n, model.dof))
    Q[:, :3] = rng.uniform(scene.bounds[0], scene.bounds[1], (n, 3))
    return Q


def near_batch(scene, model, rng, n):
    """Start and goal perturbed by small random amounts: mostly within a few cm of surfaces."""
    base = np.where(rng.integers(0, 2, (n, 1)) == 1, scene.goal, scene.start)
    s = rng.uniform(0, 1, (n, 1)) ** 2
    dq = rng.normal(0, 0.3, (n, model.dof)) * s
    dq[:, :3] = rng.normal(0, 0.08, (n, 3)) * s
    return np.clip(base + dq, model.lower, model.upper)


def coal_in_collision(scene, model, Q):
    import coal

    bvh = []
    for o in scene.obstacles:
        b = coal.BVHModelOBBRSS()
        b.beginModel(len(o.mesh.faces), len(o.mesh.vertices))
        b.addVertices(np.asarray(o.mesh.vertices, float))
        b.addTriangles(np.asarray(o.mesh.faces, dtype=np.int64))
        b.endModel()
        bvh.append(b)
    boxes = np.stack([o.mesh.bounds for o in scene.obstacles])  # (K, 2, 3)
    t0 = time.perf_counter()
    A, B = (x.transpose(2, 0, 1) for x in capsules_soa(model, pose_soa(model, Q)))  # (N, C, 3)
    r = model.capsule_radius
    d = B - A
    L = np.linalg.norm(d, axis=-1)
    z = d / np.maximum(L, 1e-12)[..., None]
    t = np.where((np.abs(z[..., 0]) < 0.9)[..., None], [1.0, 0, 0], [0, 1.0, 0])
    x = np.cross(t, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    R = np.stack([x, np.cross(z, x), z], -1)
    M = 0.5 * (A + B)
    g = np.maximum(np.maximum(boxes[:, 0] - np.maximum(A, B)[..., None, :], np.minimum(A, B)[..., None, :] - boxes[:, 1]), 0)
    near = np.linalg.norm(g, axis=-1) <= r[:, None]
    I = coal.Transform3s()
    req = coal.CollisionRequest()
    shapes = {}
    hit = np.zeros(len(Q), bool)
    for n in range(len(Q)):
        for c, k in zip(*np.nonzero(near[n])):
            key = (c, round(float(L[n, c]), 9))
            cap = shapes.get(key) or shapes.setdefault(key, coal.Capsule(r[c], L[n, c]))
            if coal.collide(cap, coal.Transform3s(R[n, c], M[n, c]), bvh[k], I, req, coal.CollisionResult()):
                hit[n] = True
                break
    return hit, time.perf_counter() - t0


def _throughput() -> dict:
    """configs/s of in_collision on the near and the uniform batch (best of 5), and the
    answers' digest (the same code answers the same)."""
    import hashlib

    base = model_mod.load()
    sc = scene_mod.load(ROOT / "scenes" / "walk_bend.yaml", base)
    m = sc.model(base)
    ch = Checker(sc, m)
    rng = np.random.default_rng(0)
    Q = random_batch(sc, m, rng, N)
    Qn = near_batch(sc, m, rng, N)
    out = {}
    for name, X in (("near", Qn), ("uniform", Q)):
        out[name] = N / common.best_of(lambda: ch.in_collision(X))
        out[name + "_cpu"] = N / _best_cpu(lambda: ch.in_collision(X))
        out[name + "_answers"] = hashlib.sha256(np.packbits(ch.in_collision(X)).tobytes()).hexdigest()[:12]
    # edge_free, the planner's other load: 50 edges between near configurations (about 15k checks)
    qa, qb = Qn[:50], Qn[50:100]
    out["edges"] = 50 / _best_cpu(lambda: ch.edge_free(qa, qb), 3)
    out["edges_answers"] = hashlib.sha256(np.packbits(ch.edge_free(qa, qb)).tobytes()).hexdigest()[:12]
    return out


def _best_cpu(fn, repeat: int = 5) -> float:
    """Best CPU time [s] of this process over ``repeat`` calls, after one warm-up: on a shared
    machine steadier than the wall time, which counts the other processes' turns too."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def compare(old: Path, rounds: int = 3) -> None:
    """Before (OLD) and after (this checkout), alternating in fresh processes."""
    best = {"before": {}, "after": {}}
    for _ in range(rounds):
        for label, src in (("before", str(old.resolve())), ("after", str(ROOT))):
            env = {**os.environ, "HUMO_BENCH_SRC": src}
            res = subprocess.run([sys.executable, __file__, "--throughput-json"], env=env, check=True,
                                 capture_output=True, text=True).stdout
            r = json.loads(res.strip().splitlines()[-1])
            for k, v in r.items():  # rates: the best round; answers: must not change between rounds
                best[label][k] = max(best[label].get(k, 0.0), v) if isinstance(v, float) else v
    b, a = best["before"], best["after"]
    rows = []
    for k in ("near", "uniform"):
        c = k + "_cpu"
        rows.append((f"in_collision, 10,000 {k}: before ({old})",
                     f"{b[k]:,.0f} configs/s wall, {b[c]:,.0f} CPU", "-", "-"))
        rows.append((f"in_collision, 10,000 {k}: after",
                     f"{a[k]:,.0f} configs/s wall ({a[k] / b[k]:.2f}x), {a[c]:,.0f} CPU ({a[c] / b[c]:.2f}x)",
                     ">= 100,000" if k == "near" else "-", ("yes" if a[k] >= 1e5 else "NO") if k == "near" else "-"))
        rows.append((f"  same answers as before ({k})", "yes" if a[k + "_answers"] == b[k + "_answers"] else "NO",
                     "yes", "yes" if a[k + "_answers"] == b[k + "_answers"] else "NO"))
    rows.append(("edge_free, 50 near edges: before", f"{b['edges']:,.1f} edges/s CPU", "-", "-"))
    rows.append(("edge_free, 50 near edges: after", f"{a['edges']:,.1f} edges/s CPU ({a['edges'] / b['edges']:.2f}x)",
                 "-", "-"))
    rows.append(("  same answers as before (edges)", "yes" if a["edges_answers"] == b["edges_answers"] else "NO", "yes",
                 "yes" if a["edges_answers"] == b["edges_answers"] else "NO"))
    common.table(f"collision before/after: Walk & Bend, best of {rounds} alternating rounds", rows)
    print(f"\nload average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--compare", type=Path, default=None, help="Time the humo package in this folder too.")
    ap.add_argument("--throughput-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.throughput_json:
        print(json.dumps(_throughput()))
        return
    if args.compare is not None:
        compare(args.compare)
        return
    path = ROOT / "scenes" / "walk_bend.yaml"
    base = model_mod.load()
    t0 = time.perf_counter()
    sc = scene_mod.load(path, base)
    t_load = time.perf_counter() - t0
    m = sc.model(base)
    tmp = Path(tempfile.mkdtemp(prefix="humo-bench-"))
    try:
        t0 = time.perf_counter()
        Checker(sc, m, cache_dir=tmp)
        t_cold = time.perf_counter() - t0
        t_warm = common.best_of(lambda: Checker(sc, m, cache_dir=tmp), repeat=3, warmup=0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ch = Checker(sc, m)
    rng = np.random.default_rng(0)
    Q = random_batch(sc, m, rng, N)
    Qn = near_batch(sc, m, rng, N)
    t_col = common.best_of(lambda: ch.in_collision(Q))
    t_near = common.best_of(lambda: ch.in_collision(Qn))
    t_fk = common.best_of(lambda: capsules_soa(m, pose_soa(m, Q)))
    t_clr = common.best_of(lambda: ch.clearance(Qn[:2000]), repeat=3)
    clr = blend_settings.load().criteria.clr
    nodes = Qn[:clr.max_frames]
    t_ratio = common.best_of(lambda: clearance_ratio(m, ch, nodes, np.random.default_rng(0), samples=clr.samples,
                                                     reach=clr.reach, sobol=clr.sobol), repeat=3)
    n_samples = len(nodes) * len(m.components) * clr.samples
    mine = ch.in_collision(Q)
    mine_near = ch.in_collision(Qn)
    hit_coal, t_coal = coal_in_collision(sc, m, Q)
    hit_coal_near, _ = coal_in_collision(sc, m, Qn)
    ratio = (N / t_col) / (N / t_coal)
    rows = [
        ("scene", f"{sc.name}: {len(sc.obstacles)} obstacles, {sc.triangle_count():,} triangles", "-", "-"),
        ("scene load (YAML + mesh generation)", f"{t_load:.2f} s", "-", "-"),
        ("build, warm (field from cache)", f"{t_warm:.2f} s", "<= 2 s", "yes" if t_warm <= 2 else "NO"),
        ("build, cold (field computed)", f"{t_cold:.2f} s", "<= 2 s", "yes" if t_cold <= 2 else "NO"),
        ("in_collision, 10,000 near start/goal", f"{N / t_near:,.0f} configs/s ({mine_near.mean():.0%} colliding)",
         ">= 100,000", "yes" if N / t_near >= 1e5 else "NO"),
        ("in_collision, 10,000 uniform random", f"{N / t_col:,.0f} configs/s ({mine.mean():.0%} colliding)", "-", "-"),
        ("  (forward kinematics alone, same batch)", f"{N / t_fk:,.0f} configs/s", "-", "-"),
        ("coal capsule-vs-BVH, same 10,000", f"{N / t_coal:,.0f} configs/s (obstacles only)", "-", "-"),
        ("humo / coal", f"{ratio:.0f}x", "-", "-"),
        ("clearance [m], 2,000 near start/goal", f"{2000 / t_clr:,.0f} configs/s", "-", "-"),
        (f"CLR, {len(nodes)} nodes x {len(m.components)} components x {clr.samples} samples",
         f"{t_ratio:.2f} s ({n_samples / t_ratio:,.0f} samples/s)", "< 1 s", "yes" if t_ratio < 1 else "NO"),
    ]
    common.table("collision: Walk & Bend", rows)
    for what, theirs, ours in (("uniform", hit_coal, mine), ("near", hit_coal_near, mine_near)):
        missed = int((theirs & ~ours).sum())
        print(f"\n{what}: coal finds an obstacle hit the checker calls free in {missed} of {N} configurations (must be 0)")


if __name__ == "__main__":
    main()
