"""Start-up time of the ``humo`` command: median wall time of ``humo --help`` and
``humo plan --help`` (each a fresh process, 10 runs) beside the 0.2 s target, and the
heavy modules ``import humo.cli.main`` loads (there should be none).

    .venv/bin/python benchmarks/bench_startup.py [--runs 10] [--src OLD]

``--src OLD`` also times the humo package found in the folder OLD (e.g. an earlier commit,
``git archive HEAD~1 humo | tar -x -C /tmp/old``), in the same run.

Profile one start-up with ``python -X importtime -c 'import humo.cli.main'``.
"""
from __future__ import annotations

import common  # noqa: F401  (pins one thread, as every benchmark)

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET = 0.2  # [s] issue 14
HEAVY = ("numpy", "scipy", "scipy.optimize", "trimesh", "embreex", "humo.collision", "humo.plan", "humo.blend")


def humo_command() -> list[str]:
    """The installed console script next to this interpreter, else ``python -m humo.cli.main``."""
    script = Path(sys.executable).with_name("humo")
    if script.exists():
        return [str(script)]
    found = shutil.which("humo")
    return [found] if found else [sys.executable, "-m", "humo.cli.main"]


def median_wall(argv: list[str], runs: int) -> tuple[float, float]:
    """Median wall time and median CPU time (user + sys) [s] of ``runs`` fresh processes
    running ``argv``.  On a loaded machine the CPU time is the steadier of the two."""
    wall, cpu = [], []
    for _ in range(runs):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
        wall.append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return statistics.median(wall), statistics.median(cpu)


def from_source(src: Path) -> list[str]:
    """Run the CLI of the humo package in folder ``src`` instead of the installed one."""
    code = f"import sys; sys.path.insert(0, {str(src)!r}); from humo.cli.main import entry; entry()"
    return [sys.executable, "-c", code]


def heavy_imports(src: Path | None = None) -> list[str]:
    path = f"sys.path.insert(0, {str(src)!r}); " if src else ""
    code = f"import sys; {path}import humo.cli.main; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return out.split()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--src", type=Path, default=None, help="Also time the humo package in this folder.")
    args = ap.parse_args()
    python, python_cpu = median_wall([sys.executable, "-c", "pass"], args.runs)
    rows = [("python -c pass (floor)", f"{python:.3f} s (cpu {python_cpu:.3f} s)", "-", "-")]
    builds = [("", humo_command(), None)]
    if args.src is not None:
        builds.insert(0, (f"[{args.src}] ", from_source(args.src.resolve()), args.src.resolve()))
    for label, humo, src in builds:
        for sub in (["--help"], ["plan", "--help"]):
            t, cpu = median_wall(humo + sub, args.runs)
            rows.append((f"{label}humo {' '.join(sub)}, median of {args.runs}", f"{t:.3f} s (cpu {cpu:.3f} s)",
                         f"< {TARGET} s",
                         "yes" if t < TARGET else "NO"))
        heavy = heavy_imports(src)
        rows.append((f"{label}heavy modules after import humo.cli.main", ", ".join(heavy) or "none", "none",
                     "yes" if not heavy else "NO"))
    common.table("humo start-up", rows)
    print(f"\nload average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (wall times grow with it)")


if __name__ == "__main__":
    main()
