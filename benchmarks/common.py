"""Shared benchmark helpers: one-core pinning, timing, a table printer with the machine."""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # targets are per core

import platform
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def best_of(fn, repeat: int = 5, warmup: int = 1) -> float:
    """Best wall time [s] of ``repeat`` calls after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def table(title: str, rows: list[tuple[str, str, str, str]]) -> None:
    """rows: (what, measured, target, verdict)."""
    print(f"\n## {title}\nmachine: {machine()} (one core)\n")
    w = [max(len(r[i]) for r in rows + [("what", "measured", "target", "ok")]) for i in range(4)]
    head = ("what", "measured", "target", "ok")
    print(" | ".join(h.ljust(w[i]) for i, h in enumerate(head)))
    print("-|-".join("-" * x for x in w))
    for r in rows:
        print(" | ".join(c.ljust(w[i]) for i, c in enumerate(r)))


def scene_path(name: str):
    """The YAML of a scene name: ``scenes/NAME.yaml`` (the paper's benchmarks), else
    ``scenes/extra/NAME.yaml`` (the easy reaches of issue 14); a path ending in .yaml as given."""
    if name.endswith(".yaml"):
        return Path(name)
    main = REPO / "scenes" / f"{name}.yaml"
    extra = REPO / "scenes" / "extra" / f"{name}.yaml"
    return main if main.exists() or not extra.exists() else extra


def scene_names() -> list[str]:
    """Every scene name :func:`scene_path` knows: the benchmarks, then the extras."""
    return [p.stem for p in sorted((REPO / "scenes").glob("*.yaml"))] + \
        [p.stem for p in sorted((REPO / "scenes" / "extra").glob("*.yaml"))]
