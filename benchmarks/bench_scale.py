"""A study through the Makefile pipeline (pipeline.mk): how its wall time scales with
``make -j N``, and the peak memory of every stage, each humo step run under
``/usr/bin/time -v`` by a ``RUN`` wrapper.

    python benchmarks/bench_scale.py [--jobs 1,2] [--scene picking] [--seeds 2]
                                     [--memory-scene walk_bend] [--out DIR]

1. Scaling: ``make -j N all SCENES=SCENE SEEDS='0 .. seeds-1'`` into a fresh study folder per
   N, with the collision caches warm (built once before), so every N does the same work.  It
   prints the wall time per N, the speed-up over the first N, the parallel efficiency and
   the sum of the steps' own wall times (what a scheduler would bill).
2. Peak memory: the biggest scene (Walk & Bend, 365k triangles) through ``make -j 2 all`` for
   seed 0 with an empty ``HUMO_CACHE``, so that the plan step pays the cold build of the
   distance field, as a fresh cluster node does.  Per stage: maximum resident set size,
   target under 2 GB; the scaling runs' maxima beside it.

The posture database is ../shared/cmu indexed once (``humo mocap index``) and passed to every
step as MOCAP=db.npz.  About 4 minutes on 2 cores.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
TARGET_GB = 2.0
WRAPPER = """#!/bin/sh
# RUN wrapper of bench_scale.py: one /usr/bin/time -v report per humo step.
log=$(mktemp '{logs}/step.XXXXXX')
printf '%s\\n' "$*" > "$log.cmd"
exec /usr/bin/time -v -o "$log" "$@"
"""


def stage_name(cmd: str) -> str:
    """A humo step's command line -> its stage, named by what it writes ("plan -> hmp.npz"),
    or for ``check`` (which prints to stdout) by what it reads ("check hmt2.npz")."""
    w = cmd.split()
    i = next(k for k, x in enumerate(w) if Path(x).name == "humo") + 1
    while w[i].startswith("-"):
        i += 1
    sub = w[i]
    if "-o" in w:
        return f"{sub} -> {Path(w[w.index('-o') + 1]).name}"
    args = [x for x in w[i + 1:] if not x.startswith("-")]
    return f"{sub} {Path(args[0]).name}" if args else sub


def parse_time_v(text: str) -> dict:
    """``/usr/bin/time -v`` report -> {"wall": s, "user": s, "sys": s, "rss_kb": kB, "exit": int}."""
    def field(label):
        m = re.search(rf"^\s*{re.escape(label)}:\s*(.+)$", text, re.M)
        return m.group(1).strip() if m else None

    wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss)") or "0:0"
    secs = 0.0
    for part in wall.split(":"):
        secs = secs * 60 + float(part)
    return {"wall": secs, "user": float(field("User time (seconds)") or 0), "sys": float(field("System time (seconds)") or 0),
            "rss_kb": int(field("Maximum resident set size (kbytes)") or 0), "exit": int(field("Exit status") or 0)}


def read_steps(logs: Path) -> list[dict]:
    out = []
    for cmd in sorted(logs.glob("step.*.cmd"), key=lambda p: p.stat().st_mtime_ns):  # in the order they started
        report = cmd.with_suffix("")
        text = report.read_text() if report.exists() else ""
        out.append({"stage": stage_name(cmd.read_text().strip()), **parse_time_v(text)})
    return out


def make_study(study: Path, jobs: int, scene: str, seeds: list[int], db: Path, env: dict) -> tuple[float, list[dict]]:
    """Run ``make -j jobs all`` for one study; (wall seconds, its steps)."""
    logs = study / "time"
    logs.mkdir(parents=True)
    wrap = study / "run.sh"
    wrap.write_text(WRAPPER.format(logs=logs))
    wrap.chmod(0o755)
    cmd = ["make", "--no-print-directory", "-C", str(ROOT), f"-j{jobs}", "all", f"SCENES={scene}",
           f"SEEDS={' '.join(map(str, seeds))}", f"STUDY={study}", f"MOCAP={db}", f"RUN={wrap}",
           f"HUMO={BIN / 'humo'} -q", "STUDY_SETUP="]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if r.returncode:
        sys.exit(f"bench_scale: {' '.join(cmd)} failed:\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return wall, read_steps(logs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", default="1,2", help="make -j values, comma separated (default 1,2)")
    ap.add_argument("--scene", default="picking")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--memory-scene", default="walk_bend", help="'' skips the peak-memory study")
    ap.add_argument("--cmu", default=str(ROOT.parent / "shared" / "cmu"))
    ap.add_argument("--out", default=None, help="keep the studies here (default: a temporary folder)")
    ap.add_argument("--json", default=None, help="save the figures here")
    args = ap.parse_args()
    if not Path(args.cmu).exists() or not Path("/usr/bin/time").exists() or shutil.which("make") is None:
        print("bench_scale: needs ../shared/cmu, /usr/bin/time and GNU make; skipped")
        return
    jobs = [int(x) for x in args.jobs.split(",")]
    seeds = list(range(args.seeds))
    work = Path(args.out or tempfile.mkdtemp(prefix="humo-bench-scale-"))
    work.mkdir(parents=True, exist_ok=True)
    for old in [*work.glob("j[0-9]*"), work / "memory", work / "cache-cold"]:
        shutil.rmtree(old, ignore_errors=True)  # this script's own folders of an earlier run
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    t0 = time.perf_counter()
    db = work / "db.npz"
    subprocess.run([str(BIN / "humo"), "-q", "mocap", "index", args.cmu, "-o", str(db)], check=True, env=env)
    t_index = time.perf_counter() - t0
    # warm the collision caches of the scaling scene, so that every -j does the same work
    subprocess.run([sys.executable, "-c", "import sys; from humo import model, scene; from humo.collision import Checker;"
                    "b = model.load(); s = scene.load(sys.argv[1], b); Checker(s, s.model(b))",
                    str(ROOT / "scenes" / f"{args.scene}.yaml")], check=True, env=env)
    load0 = os.getloadavg()
    scaling = {}
    for j in jobs:
        wall, steps = make_study(work / f"j{j}", j, args.scene, seeds, db, env)
        scaling[j] = {"wall": wall, "steps": steps}
    memory = None
    if args.memory_scene:
        cold = work / "cache-cold"
        cold.mkdir()
        wall, steps = make_study(work / "memory", 2, args.memory_scene, [0], db, {**env, "HUMO_CACHE": str(cold)})
        memory = {"wall": wall, "steps": steps}

    print(f"\n## The Makefile pipeline: make -j N all, SCENES={args.scene} SEEDS='{' '.join(map(str, seeds))}'"
          f" (MOCAP: {args.cmu} indexed, {t_index:.1f} s)")
    print(f"machine: {common.machine()} ({len(os.sched_getaffinity(0))} usable), load average before "
          f"{load0[0]:.2f}, after {os.getloadavg()[0]:.2f}\n")
    base = scaling[jobs[0]]["wall"]
    print("| make -j | steps | wall [s] | speed-up over -j" + f"{jobs[0]} | efficiency | sum of step walls [s] | user+sys [s] |")
    print("|---|---|---|---|---|---|---|")
    for j, r in scaling.items():
        su = base / r["wall"]
        print(f"| {j} | {len(r['steps'])} | {r['wall']:.1f} | {su:.2f}x | {su / (j / jobs[0]):.0%} | "
              f"{sum(s['wall'] for s in r['steps']):.1f} | {sum(s['user'] + s['sys'] for s in r['steps']):.1f} |")
    if memory:
        print(f"\n## Peak memory per stage (maximum resident set size, /usr/bin/time -v); target under {TARGET_GB:g} GB\n")
        print(f"{args.memory_scene} seed 0, make -j 2, empty HUMO_CACHE (the plan builds the distance field cold), "
              f"{memory['wall']:.1f} s; beside it the largest of the {args.scene} runs above\n")
        other = {}
        for r in scaling.values():
            for s in r["steps"]:
                other[s["stage"]] = max(other.get(s["stage"], 0), s["rss_kb"])
        print(f"| stage | {args.memory_scene}: peak [MB] | wall [s] | {args.scene}: peak [MB] | under {TARGET_GB:g} GB |")
        print("|---|---|---|---|---|")
        for s in memory["steps"]:
            mb = s["rss_kb"] / 1024
            print(f"| {s['stage']} | {mb:,.0f} | {s['wall']:.1f} | {other.get(s['stage'], 0) / 1024:,.0f} | "
                  f"{'yes' if mb < TARGET_GB * 1024 else 'NO'} |")
        peak = max(memory["steps"], key=lambda s: s["rss_kb"])
        print(f"\nlargest: {peak['stage']}, {peak['rss_kb'] / 1024:,.0f} MB")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"machine": common.machine(), "scene": args.scene, "seeds": seeds,
                                               "scaling": scaling, "memory_scene": args.memory_scene,
                                               "memory": memory, "command": " ".join(sys.argv)}, indent=1) + "\n")
    print(f"\nstudies kept in {work}")


if __name__ == "__main__":
    main()
