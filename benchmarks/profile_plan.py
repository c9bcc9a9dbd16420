"""Where ``humo plan``'s time goes: one ``humo.plan.planner.plan`` call per scene under
cProfile, its time summed by humo module, numpy's and the other libraries' counted where humo
called them (scene loading and the collision scene build left out).

    python benchmarks/profile_plan.py [--seed 0] [--top 8] [scene ...]

Run it against another checkout with ``PYTHONPATH=that/checkout`` (the README's "before"
column was made so).  cProfile slows numpy-heavy code unevenly (many small calls pay most),
so the shares, not the seconds, are what to compare; ``bench_plan.py`` has the timings.
"""
from __future__ import annotations

import common  # noqa: F401  (one thread per process)
import argparse
import collections
import cProfile
import pstats
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENES = ["picking", "placing", "walk_bend", "more_bending"]


def module_of(filename: str) -> str | None:
    """``humo/collision`` (the checker, one owner) or ``humo/<file>`` for humo's code, None
    for everything else (numpy, scipy, trimesh, built-ins)."""
    if "/humo/collision/" in filename:
        return "humo/collision"
    if "/humo/" in filename:
        return "humo/" + filename.split("/humo/")[-1]
    return None


def by_module(stats: pstats.Stats) -> collections.Counter:
    """Own time [s] per humo module, the time of library code (numpy, Embree, ...) counted
    where humo called it: shared among a library function's callers in proportion to the
    time each call site spent in it, up to the nearest humo frame."""
    st = stats.stats
    out: collections.Counter = collections.Counter()

    def charge(func, seconds, depth=0):
        mod = module_of(func[0])
        if mod is not None or depth > 12:
            out[mod or "other"] += seconds
            return
        callers = st[func][4] if func in st else {}
        total = sum(c[2] for c in callers.values())
        if not callers or total <= 0:
            out["other"] += seconds
            return
        for caller, c in callers.items():
            charge(caller, seconds * c[2] / total, depth + 1)

    for func, (_, _, tottime, _, _) in st.items():
        charge(func, tottime)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=SCENES)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--top", type=int, default=8)
    a = ap.parse_args()
    from humo import model as model_mod
    from humo import scene as scene_mod
    from humo.collision import Checker
    from humo.plan.planner import plan

    import humo
    print(f"humo from {Path(humo.__file__).parent}, seed {a.seed}\n")
    for name in a.scenes:
        sc = scene_mod.load(REPO / "scenes" / f"{name}.yaml")
        base = model_mod.load()
        checker = Checker(sc, sc.model(base))
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        plan(sc, base, seed=a.seed, time_limit=300, checker=checker)
        prof.disable()
        wall = time.perf_counter() - t0
        mods = by_module(pstats.Stats(prof))
        total = sum(mods.values())
        parts = ", ".join(f"{m} {100 * t / total:.0f} %" for m, t in mods.most_common(a.top))
        print(f"{name}: {wall:.2f} s under cProfile; {parts}")


if __name__ == "__main__":
    main()
