"""Concurrent `humo plan` runs (issue 16, "Parallel"): RUNS processes started at once on one
scene, each to its own output, over one cold collision cache; then WRITERS processes with
different seeds all writing the same output.

    python benchmarks/bench_parallel.py [--runs 10] [--writers 2] [--scene picking] [--seed 5]

Prints the success count and the wall time of the distinct-output runs (with the time each
was seen done, and how many cache files were built), whether their outputs are byte-identical in
``q``, ``t`` and arrays (same seed), and for the shared output whether the file that
survived loads whole (every zip member's CRC) and equals, array for array, the output of
exactly one of the writers (each writer's seed is also run to a distinct reference file).
Exit 1 when a run failed or a check did not hold.  Too slow for `make test` (10 plans of
Picking took 71 s on 2 busy cores, load 4.5); tests/reliability/test_parallel.py runs four.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import common  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
HUMO = Path(sys.executable).parent / "humo"


def launch(scene: Path, jobs: list[tuple[int, Path]], cache: Path) -> list[tuple[int, float, str]]:
    """Start every (seed, output) plan at once; (exit code, seconds, stderr) of each."""
    env = dict(os.environ, HUMO_CACHE=str(cache))
    t0 = time.perf_counter()
    procs = [subprocess.Popen([str(HUMO), "-q", "plan", str(scene), "--seed", str(seed), "-o", str(out)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for seed, out in jobs]
    done = []
    for p in procs:
        _, err = p.communicate(timeout=1800)
        done.append((p.returncode, time.perf_counter() - t0, err.strip()))
    return done


def same_content(a, b) -> bool:
    """q, t and every array byte-identical."""
    import numpy as np

    if a.q.tobytes() != b.q.tobytes() or a.t is None or b.t is None or a.t.tobytes() != b.t.tobytes():
        return False
    return sorted(a.arrays) == sorted(b.arrays) and all(
        np.asarray(a.arrays[k]).tobytes() == np.asarray(b.arrays[k]).tobytes() for k in a.arrays)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10, help="concurrent runs to distinct outputs")
    ap.add_argument("--writers", type=int, default=2, help="concurrent runs (seeds SEED+1...) to one output")
    ap.add_argument("--scene", default="picking")
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args()
    from humo.io import artifacts

    scene = ROOT / "scenes" / f"{args.scene}.yaml"
    ok = True
    with tempfile.TemporaryDirectory(prefix="humo-parallel-") as tmp:
        d = Path(tmp)
        print(f"machine: {common.machine()}")
        res = launch(scene, [(args.seed, d / f"run{i}.npz") for i in range(args.runs)], d / "cache")
        wall = max(r[1] for r in res)
        good = sum(r[0] == 0 for r in res)
        built = len([p for p in (d / "cache").rglob("*") if p.is_file() and not p.name.endswith(".lock")])
        print(f"{args.runs} concurrent plans of {args.scene} (seed {args.seed}) to distinct outputs: "
              f"{good}/{args.runs} succeeded, wall {wall:.1f} s; runs done at "
              + ", ".join(f"{r[1]:.1f}" for r in res) + f" s; {built} cache files")
        for i, (rc, _, err) in enumerate(res):
            if rc != 0:
                print(f"  run{i}: exit {rc}: {err.splitlines()[-1] if err else ''}")
        ok &= good == args.runs
        if good:
            arts = [artifacts.load(d / f"run{i}.npz") for i, r in enumerate(res) if r[0] == 0]
            same = all(same_content(arts[0], a) for a in arts[1:])
            print(f"  outputs byte-identical in q, t and arrays: {same}")
            ok &= same
        leftovers = [p.name for p in d.rglob("*") if ".tmp" in p.name]
        print(f"  temporary files left: {len(leftovers)}")
        ok &= not leftovers

        if args.writers > 1:
            seeds = [args.seed + 1 + k for k in range(args.writers)]
            shared = d / "shared.npz"
            jobs = [(s, shared) for s in seeds] + [(s, d / f"ref{s}.npz") for s in seeds]
            res = launch(scene, jobs, d / "cache")
            good = sum(r[0] == 0 for r in res)
            print(f"{args.writers} writers (seeds {', '.join(map(str, seeds))}) of one output, with a reference "
                  f"run per seed: {good}/{len(jobs)} succeeded, wall {max(r[1] for r in res):.1f} s")
            ok &= good == len(jobs)
            with zipfile.ZipFile(shared) as z:
                whole = z.testzip() is None
            survivor = artifacts.load(shared, "HMP")
            refs = {s: artifacts.load(d / f"ref{s}.npz") for s in seeds}
            matches = [s for s, r in refs.items() if same_content(survivor, r)]
            distinct = len({r.q.tobytes() for r in refs.values()}) == len(refs)
            print(f"  survivor: every member's CRC holds: {whole}; equals the output of seed(s) {matches} "
                  f"(meta seed {survivor.meta.get('seed')}); the writers' outputs differ: {distinct}")
            ok &= whole and distinct and matches == [survivor.meta.get("seed")]
    print("ok" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
