"""Planning success over seeds and median planning time per benchmark scene, beside the
paper's Table 2 planning column.

    python benchmarks/bench_plan.py [--seeds 20] [--time-limit 60] [--jobs 2] [scene ...]

Each (scene, seed) runs in a worker process (``--jobs`` at a time, one thread each).  The
planning time is ``humo.plan.planner.plan``'s own total (scene loading and the collision
scene build excluded, reported separately), wall clock and the worker's CPU time (on a machine
shared with other work the wall clock grows with the load; the CPU time much less).  Targets:
success >= 95 %; median at or below the paper's time (ambition: 10x below).
"""
from __future__ import annotations

import common  # noqa: F401  (one thread per process)
import argparse
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

SCENES = ["picking", "placing", "walk_bend", "more_bending"]
PAPER = {"picking": 0.339, "placing": 2.402, "walk_bend": 9.765}  # Table 2, planning [s]
#: More Bending is not in the paper; its target is Walk & Bend's time (issue 14).
TARGET = {**PAPER, "more_bending": PAPER["walk_bend"]}


def _run(args):
    scene_name, seed, limit = args
    import numpy as np  # noqa: F401

    from humo import model as model_mod
    from humo import scene as scene_mod
    from humo.collision import Checker
    from humo.errors import PlanningFailed
    from humo.plan.planner import plan

    sc = scene_mod.load(common.scene_path(scene_name))
    base = model_mod.load()
    model = sc.model(base)
    t0 = time.perf_counter()
    checker = Checker(sc, model)
    build = time.perf_counter() - t0
    t1, c1 = time.perf_counter(), time.process_time()
    try:
        r = plan(sc, base, seed=seed, time_limit=limit, checker=checker)
        ok, frames = True, len(r.q)
    except PlanningFailed:
        ok, frames = False, 0
    return scene_name, seed, ok, time.perf_counter() - t1, build, frames, time.process_time() - c1


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=SCENES)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    jobs = [(s, seed, a.time_limit) for s in a.scenes for seed in range(a.seeds)]
    results = {}
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        for name, seed, ok, secs, build, frames, cpu in ex.map(_run, jobs):
            results.setdefault(name, []).append((ok, secs, build, cpu))
    rows = []
    for name in a.scenes:
        rs = results[name]
        succ = [r for r in rs if r[0]]
        rate = len(succ) / len(rs)
        med = statistics.median([r[1] for r in succ]) if succ else float("nan")
        paper = TARGET.get(name)
        if paper and succ:
            ratio = f"{paper / med:.1f}x faster" if med <= paper else f"{med / paper:.1f}x slower"
        else:
            ratio = "-"
        cpu = statistics.median([r[3] for r in succ]) if succ else float("nan")
        rows.append((name, f"{100 * rate:.0f}% ({len(succ)}/{len(rs)})", f"{med:.3f} s", f"{cpu:.3f} s",
                     (f"{paper:.3f} s" if name in PAPER else f"({paper:.3f} s target)") if paper else "-", ratio,
                     f"{statistics.median([r[2] for r in rs]):.2f} s"))
    print(f"\n## planning: {a.seeds} seeds per scene, {a.time_limit:.0f} s limit each, {a.jobs} processes")
    print(f"machine: {common.machine()}, load average {os.getloadavg()[0]:.1f} at the end\n")
    head = ("scene", "success (target >= 95%)", "median time", "median CPU time", "paper Table 2", "vs paper",
            "collision build")
    print(" | ".join(head))
    print("|".join("---" for _ in head))
    for r in rows:
        print(" | ".join(r))


if __name__ == "__main__":
    main()
