"""The blend stages on the four benchmark scenes: seconds per module in the paper's Table 2
columns (search&mapping, PS, TV, CLR, blend) beside the paper's, and the quality of HMT-I
against the HMP (mean PS per component, mean TV per elbow and knee).

    python benchmarks/bench_blend.py [--mocap ../shared/cmu] [--seed 0] [SCENE ...]

Each scene is planned once (seed ``--seed``, not timed here: bench_plan does that), then
mapped, scored, blended and the HMT-I scored again, in this process, with the posture
database and the collision scene loaded once per scene (their load is not a Table 2 column).
search_mapping is the best of three runs of the map stage, each building the search index of
the database anew (the other columns are one run each; they are far from their targets).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import common  # noqa: F401  (pins one thread per process)
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from humo import model as model_mod, scene as scene_mod  # noqa: E402
from humo.blend import clipindex, settings as settings_mod  # noqa: E402
from humo.blend.stages import blend_stage, criteria_stage, map_stage  # noqa: E402
from humo.context import Context  # noqa: E402
from humo.io.artifacts import Artifact, make_meta  # noqa: E402
from humo.plan.planner import plan  # noqa: E402

SCENES = ("picking", "placing", "walk_bend", "more_bending")
PAPER = {  # Table 2: search&mapping, PS, TV, CLR, blend [s]
    "picking": (0.188, 0.516, 4.235, 26.79, 2.844),
    "placing": (0.188, 0.625, 3.157, 28.95, 3.578),
    "walk_bend": (6.419, 0.779, 6.784, 30.67, 10.52),
}
COLUMNS = ("search_mapping", "ps", "tv", "clr", "blend")
REPEAT_MAP = 3  # search_mapping: best of this many runs, each with the index built anew


def run(name: str, mocap: str, seed: int) -> dict:
    sc = scene_mod.load(ROOT / "scenes" / f"{name}.yaml")
    base = model_mod.load()
    res = plan(sc, base, seed=seed, time_limit=sc.time_limit)
    meta = make_meta(scene_path=sc.path, model=base, seed=seed, planner=res.stats)
    hmp = Artifact("HMP", res.q, res.t, meta, {"s": res.s, "phase": res.phase})
    ctx = Context(sc.path, sc, base, sc.model(base))
    db = ctx.database(mocap)
    ctx.checker
    cfg = settings_mod.load()
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    mapped = map_stage(hmp, ctx, db, mocap, cfg)
    crit = criteria_stage(mapped, ctx, db, mocap, cfg, rng)
    hmt1 = blend_stage(hmp, mapped, crit, ctx, db, mocap, cfg)
    total = time.perf_counter() - t0
    # Search and mapping is a fraction of a second: on a shared machine one run can take twice
    # as long as the next, so its column is the best of REPEAT_MAP runs, each from scratch (the
    # search index of the database rebuilt, as `humo map` does in a fresh process).
    mapping_seconds = [mapped.meta["seconds"]["search_mapping"]]
    for _ in range(REPEAT_MAP - 1):
        clipindex.clear_cache()
        mapping_seconds.append(map_stage(hmp, ctx, db, mocap, cfg).meta["seconds"]["search_mapping"])
    crit1 = criteria_stage(hmt1, ctx, db, mocap, cfg, np.random.default_rng(seed))
    sec = {**mapped.meta["seconds"], **crit.meta["seconds"], **hmt1.meta["seconds"]}
    sec["search_mapping"] = min(mapping_seconds)
    j = {n: i for i, n in enumerate(base.joint_names)}
    tv_joints = ("lradius_rx", "rradius_rx", "ltibia_rx", "rtibia_rx")
    return {
        "seconds": {c: sec[c] for c in COLUMNS}, "total": total, "mapping_runs": mapping_seconds,
        "ps": (crit.arrays["ps"].mean(0), crit1.arrays["ps"].mean(0)),
        "tv": ({k: crit.arrays["tv_joint"][:, j[k]].mean() for k in tv_joints},
               {k: crit1.arrays["tv_joint"][:, j[k]].mean() for k in tv_joints}),
        "mapping": [(p["clip"], p["start"], p["end"], p["seconds"], p["energy"], p["rms_mean"], p["fitted"],
                     p["segments"]) for p in mapped.meta["mapping"]],
        "collisions": hmt1.meta["hmt1"]["collision_frames"], "frames": len(hmt1.q),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=SCENES)
    ap.add_argument("--mocap", default=str(ROOT.parent / "shared" / "cmu"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.mocap != "deepmimic" and not Path(args.mocap).exists():
        print(f"bench_blend: {args.mocap} not found; skipped")
        return
    out = {n: run(n, args.mocap, args.seed) for n in args.scenes}
    print(f"\n## Blend stages: seconds per module (Table 2 columns), --mocap {args.mocap}, seed {args.seed}")
    print(f"machine: {common.machine()} (one core)\n")
    print("| scene | " + " | ".join(f"{c} humo / paper" for c in COLUMNS) + " | sum humo / paper |")
    print("|---" * (len(COLUMNS) + 2) + "|")
    for n, r in out.items():
        p = PAPER.get(n)
        cells = [f"{r['seconds'][c]:.3f} / {p[i]:.3f}" if p else f"{r['seconds'][c]:.3f} / -"
                 for i, c in enumerate(COLUMNS)]
        s = sum(r["seconds"].values())
        print(f"| {n} | " + " | ".join(cells) + f" | {s:.2f} / {sum(p):.2f} |" if p else
              f"| {n} | " + " | ".join(cells) + f" | {s:.2f} / - |")
    print("\ntarget: every column at or below the paper's; CLR under 1 s per scene")
    print("\n## HMT-I against the HMP: mean PS per component (higher is closer to the database)\n")
    print("| scene | " + " | ".join(f"A{k + 1} HMP / HMT-I" for k in range(5)) + " |")
    print("|---" * 6 + "|")
    for n, r in out.items():
        a, b = r["ps"]
        print(f"| {n} | " + " | ".join(f"{x:.3f} / {y:.3f}" for x, y in zip(a, b)) + " |")
    print("\n## mean TV per elbow and knee, HMP / HMT-I (lower is closer to linear torques)\n")
    names = list(next(iter(out.values()))["tv"][0])
    print("| scene | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for n, r in out.items():
        a, b = r["tv"]
        print(f"| {n} | " + " | ".join(f"{a[k]:.2f} / {b[k]:.2f}" for k in names) + " |")
    print("\n## mapping and HMT-I\n")
    for n, r in out.items():
        m = "; ".join(f"{c} frames {a:.0f}-{b:.0f} {s:.2f} s energy {en:.3f} m² RMS {e:.3f} m "
                      f"({fit} of {segs} segments fitted)" for c, a, b, s, en, e, fit, segs in r["mapping"])
        runs = ", ".join(f"{x:.3f}" for x in r["mapping_runs"])
        print(f"- {n}: {m}; search_mapping runs {runs} s; HMT-I collides in {r['collisions']} of {r['frames']} frames (replan fixes them)")


if __name__ == "__main__":
    main()
