"""Run every benchmarks/bench_*.py in its own process (so thread pinning holds) and print
their tables, each with its default options.  ``python benchmarks/run_all.py [name ...]`` runs
those whose name contains a given word (``make bench-kernels``: ``kinematics collision``).
The long ones run only when named: the OMPL comparison (tens of minutes; ``run_all.py ompl``
or ``make bench-ompl``) and the growth with triangles and database size (``run_all.py
scaling`` or ``make bench-scaling``).  ``make bench`` calls the Makefile's bench-* targets
instead, which pass the Table 2, Fig 7, pipeline-scale and scaling scripts their seeds, jobs
and output folders."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ONLY_WHEN_NAMED = ("bench_ompl", "bench_scaling")  # long: tens of minutes


def main(argv: list[str]) -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    if argv:
        scripts = [s for s in scripts if any(a in s.stem for a in argv)]
    else:
        scripts = [s for s in scripts if s.stem not in ONLY_WHEN_NAMED]
    rc = 0
    for s in scripts:
        r = subprocess.run([sys.executable, str(s)], cwd=HERE)
        rc = rc or r.returncode
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
