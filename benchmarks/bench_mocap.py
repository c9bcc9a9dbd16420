"""The mocap library on the real CMU clips in ../shared (HUMO_SHARED overrides):

- index time for all of ../shared/cmu with 2 worker processes (target < 30 s on 2 cores),
  postures kept per component and the compression ratio;
- AMC parsing: the largest file (4 MB) with the vectorised parser against the line-by-line
  parser, both in this run (target: well under a second);
- retargeting accuracy per segment over all frames of every clip, and the cross-format check
  (ASF/AMC against the Daz BVH of takes 02_01 and 02_02).
"""
from __future__ import annotations

import common  # noqa: F401  (pins one thread per process before numpy loads)
import os
import sys
import tempfile
import time
from pathlib import Path

from humo import model as model_mod
from humo.mocap import amcframes, asfamc, library, text
from humo.mocap.accuracy import accuracy, compare
from humo.mocap.database import describe

SHARED = Path(os.environ.get("HUMO_SHARED", Path(__file__).resolve().parents[2] / "shared"))


def main() -> int:
    cmu, bvh = SHARED / "cmu", SHARED / "cmu-bvh"
    if not cmu.is_dir():
        print(f"bench_mocap: {cmu} is missing; skipped")
        return 0
    m = model_mod.load()
    rows = []

    # -- index ------------------------------------------------------------------------------
    with tempfile.TemporaryDirectory() as d:
        os.environ["HUMO_CACHE"] = d  # never hit a cache
        t0 = time.perf_counter()
        db = library.index(cmu, m, jobs=2)
        t_index = time.perf_counter() - t0
    n = db.n_frames
    rows.append((f"index ../shared/cmu ({len(db.clips)} clips, {n} frames), 2 processes", f"{t_index:.1f} s",
                 "< 30 s", "yes" if t_index < 30 else "NO"))
    for c, p in db.postures.items():
        rows.append((f"postures kept, {c} (parent {m.parent_component[c] or '-'})", f"{len(p)}",
                     "-", f"{n / len(p):.1f}x compression"))
    rows.append(("frames per second indexed", f"{n / t_index:,.0f}", "-", "-"))

    # -- AMC parsing ------------------------------------------------------------------------
    big = max(cmu.rglob("*.amc"), key=lambda p: p.stat().st_size)
    asf = asfamc.read_asf(asfamc.find_asf(big))
    t_fast = common.best_of(lambda: asfamc.read_amc(big, asf), repeat=3)
    lines = text.read_lines(big)
    start, _ = amcframes.amc_header(big, lines, True)
    n_dof = {"root": len(asf.root_order), **{b.name: len(b.dofs) for b in asf.bones if b.dofs}}
    t_slow = common.best_of(lambda: amcframes.amc_slow(big, lines, start, n_dof), repeat=2)
    t_fast_parse = common.best_of(lambda: amcframes.amc_fast(lines, start, n_dof), repeat=3)
    mb = big.stat().st_size / 1e6
    rows.append((f"read_amc {big.name} ({mb:.1f} MB), parse + rotations", f"{t_fast:.3f} s", "< 1 s",
                 "yes" if t_fast < 1 else "NO"))
    rows.append(("  parse only: vectorised vs line-by-line (same run)", f"{t_fast_parse:.3f} s vs {t_slow:.3f} s",
                 "-", f"{t_slow / t_fast_parse:.1f}x faster"))
    common.table("mocap: index and parse", rows)

    print("\n" + describe(db))

    # -- accuracy ---------------------------------------------------------------------------
    t = accuracy([cmu], m)
    print("\n## retargeting accuracy, ../shared/cmu (humo FK vs CMU's own FK, every frame of every clip)\n")
    print(t.format())
    if bvh.is_dir():
        for take in ("02_01", "02_02"):
            c = compare(cmu / "02" / f"{take}.amc", bvh / f"{take}.bvh", m, skip=3)
            print(f"\n## cross-format {take}: ASF/AMC vs Daz BVH, both retargeted (frames 3 on)\n")
            print(c.format())
    return 0


if __name__ == "__main__":
    sys.exit(main())
