"""The mocap library on the real CMU clips in ../shared (HUMO_SHARED overrides):

- index time for all of ../shared/cmu with 2 worker processes (target < 30 s on 2 cores),
  postures kept per component and the compression ratio;
- AMC parsing: the largest file (4 MB) with the vectorised parser against the line-by-line
  parser, both in this run (target: well under a second);
- issue 13's targets over every clip in ../shared/cmu and ../shared/cmu-bvh, each figure
  beside its target: what the database stores (the fit inside the joint limits) against the
  unconstrained fit, on the frames where the segment's own joint is not held at a limit
  (per clip, the worst segment: mean < 1 deg, p95 < 5 deg), and the median sole height in
  floor stance per clip (< 1 cm);
- retargeting accuracy per segment over all frames of every clip (``humo mocap accuracy``'s
  table), and the cross-format check (ASF/AMC against the Daz BVH of takes 02_01 and 02_02).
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
from humo.mocap.accuracy import KEPT_MEAN_TARGET, KEPT_P95_TARGET, SOLE_TARGET, accuracy, compare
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

    # -- issue 13's targets, every shared clip ---------------------------------------------
    folders = [d for d in (cmu, bvh) if d.is_dir()]
    t0 = time.perf_counter()
    t = accuracy(folders, m)
    t_acc = time.perf_counter() - t0
    common.table(f"mocap fidelity targets: every clip of {' and '.join(d.name for d in folders)}",
                 target_rows(t) + [("humo mocap accuracy over them (both fits)", f"{t_acc:.1f} s", "-", "-")])
    print("\n## retargeting accuracy (humo FK vs the source's own FK, every frame of every clip)\n")
    print(t.format())
    if bvh.is_dir():
        for take in ("02_01", "02_02"):
            c = compare(cmu / "02" / f"{take}.amc", bvh / f"{take}.bvh", m, skip=3)
            print(f"\n## cross-format {take}: ASF/AMC vs Daz BVH, both retargeted (frames 3 on)\n")
            print(c.format())
    return 0


def _ok(good: bool) -> str:
    return "yes" if good else "NO"


def target_rows(t) -> list[tuple[str, str, str, str]]:
    """(what, measured, target, met) for issue 13's targets on an accuracy Table."""
    rows = []
    worst = t.kept_worst()
    if worst:
        cm = max(worst, key=lambda k: worst[k][0])
        cp = max(worst, key=lambda k: worst[k][2])
        n_ok = sum(v[0] < KEPT_MEAN_TARGET and v[2] < KEPT_P95_TARGET for v in worst.values())
        rows.append(("stored vs unconstrained, worst clip's worst segment mean", f"{worst[cm][0]:.2f} deg ({cm} {worst[cm][1]})",
                     f"< {KEPT_MEAN_TARGET:g} deg", _ok(worst[cm][0] < KEPT_MEAN_TARGET)))
        rows.append(("stored vs unconstrained, worst clip's worst segment p95", f"{worst[cp][2]:.2f} deg ({cp} {worst[cp][3]})",
                     f"< {KEPT_P95_TARGET:g} deg", _ok(worst[cp][2] < KEPT_P95_TARGET)))
        rows.append(("  clips within both", f"{n_ok} of {len(worst)}", "all", _ok(n_ok == len(worst))))
    if t.soles:
        med = {k: v.median for k, v in t.soles.items()}
        w = max(med, key=lambda k: abs(med[k]))
        n_ok = sum(abs(v) < SOLE_TARGET for v in med.values())
        rows.append(("median sole height in floor stance, worst clip", f"{100 * med[w]:+.2f} cm ({w})",
                     f"|.| < {100 * SOLE_TARGET:g} cm", _ok(abs(med[w]) < SOLE_TARGET)))
        rows.append(("  clips within", f"{n_ok} of {len(med)}", "all", _ok(n_ok == len(med))))
        feet = {k: v.worst_foot for k, v in t.soles.items()}
        wf = max(feet, key=lambda k: feet[k])
        rows.append(("  per foot, worst clip's worse foot (left/right asymmetry)", f"{100 * feet[wf]:.2f} cm ({wf})",
                     "-", "-"))
        raised = {k: v.raised for k, v in t.soles.items()}
        rows.append(("  clips with stance on a raised support (> 5%)", ", ".join(
            f"{k} {100 * v:.0f}%" for k, v in sorted(raised.items()) if v > 0.05) or "none", "-", "-"))
    clips_without = t.clips - len(t.soles)
    if clips_without:
        rows.append(("clips without floor stance", str(clips_without), "0", _ok(False)))
    for sk in t.skipped:
        rows.append((f"skipped: {sk[:60]}", "-", "-", "NO"))
    return rows


if __name__ == "__main__":
    sys.exit(main())
