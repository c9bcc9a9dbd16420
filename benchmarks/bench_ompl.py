"""humo's decomposition planner against OMPL's RRT-Connect on the whole 38-DOF body, side by
side in one run: success rate and median time per scene (the paper's central claim:
decomposition beats whole-body planning in high-DOF, constrained scenes).

    python benchmarks/bench_ompl.py [--scenes picking placing walk_bend more_bending
                                              reach_shelf reach_car]
                                    [--seeds 5] [--time-limit 60] [--jobs 2] [--dev]
                                    [--json F] [--md F]

The default scenes are the four benchmarks and the two easy reaches of ``scenes/extra``
(where the space is open enough for a whole-body search to have its best chance).

Every (planner, scene, seed) runs in its own process (``--jobs`` at a time, one thread each):
OMPL's seed generator can be set once per process, a crash stays in its job, and the
nanobind "leaked" report at exit goes nowhere.  Both planners get the same scene, model,
collision checker, seed and time limit; OMPL's set-up is in ``ompl_whole_body.py`` (feet
held by a ProjectedStateSpace constraint, humo's ``check_configurations`` as the validity
checker).  Times are wall times of the planning call: humo's ``plan`` (endpoints, search,
shortcuts, smoothing, timing and ZMP pass: more work than OMPL does) against OMPL's
endpoints + setup + ``solve``; the collision scene build is excluded for both.

Without ``scenes/*.yaml`` and ``humo.scene`` (or with ``--dev``) it runs three development
scenes with a box checker defined below (floor + boxes): ``dev_open`` (stand to bend),
``dev_table`` (rise from a squat under a table with a wall behind) and ``dev_walk`` (walk
1.2 m, then bend).
"""
from __future__ import annotations

import common  # noqa: F401  (one thread per process)
import argparse
import contextlib
import io
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
REAL_SCENES = ["picking", "placing", "walk_bend", "more_bending"]
# Easy reaches (scenes/extra), where a whole-body search has the best chance (issue 14).
EXTRA_SCENES = ["reach_shelf", "reach_car"]
DEV_SCENES = ["dev_open", "dev_table", "dev_walk"]


# ------------------------------------------------------------------------------------------
# Development scenes: a fake scene object and a floor + boxes checker
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DevScene:
    """The fields of ``humo.scene.Scene`` that the planners read."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    start_support: tuple
    goal_support: tuple
    boxes: tuple = ()                  # ((lo (3,), hi (3,)), ...) axis-aligned obstacles [m]
    locomotion: str | None = None
    goal_targets: tuple = ()
    bounds: tuple = (None, None)       # root box (lo (3,), hi (3,)) [m] for walking

    def model(self, base):
        return base


class BoxChecker:
    """Collision with the floor (z = 0; support bodies may touch it, as in the real checker)
    and with axis-aligned boxes.  A capsule meets a box when one of 9 points along its axis
    is within its radius of the box (the points are at most 5 cm apart on these capsules);
    no self-collision.  Development only: the real checker is ``humo.collision.Checker``."""

    resolution = 0.02
    samples = 9

    def __init__(self, model, boxes=(), tol: float = 0.005):
        self.model, self.tol = model, tol
        self.lo = np.array([b[0] for b in boxes], float).reshape(-1, 3)
        self.hi = np.array([b[1] for b in boxes], float).reshape(-1, 3)

    def in_collision(self, Q, support=None, capsules=None, margin=0.0, pairs="any"):
        from humo import kinematics as kin

        Q = np.atleast_2d(Q)
        p0, p1, r = kin.capsules(self.model, Q)  # (N, C, 3)
        r = r + margin
        m = self.model
        exempt = np.isin(m.capsule_body, [m.contacts[s][0] for s in (support or ())])
        test = np.ones(len(r), bool) if capsules is None else np.asarray(capsules, bool)
        low = np.minimum(p0[..., 2], p1[..., 2]) - r
        hit = np.any((low < -self.tol) & test & ~exempt, axis=-1)
        if len(self.lo):
            t = np.linspace(0.0, 1.0, self.samples)
            pts = p0[..., None, :] + t[:, None] * (p1 - p0)[..., None, :]  # (N, C, S, 3)
            gap = np.maximum(np.maximum(self.lo - pts[..., None, :], pts[..., None, :] - self.hi), 0.0)
            d = np.linalg.norm(gap, axis=-1).min(axis=(-2, -1))  # (N, C)
            hit |= np.any((d < r) & test, axis=-1)
        return hit

    def explain(self, q, support=None, margin: float = 0.0):  # the Checker's signature
        return []


def _align_feet(model, q, ref, support):
    """``q`` translated in x, y so that its support contact points' centre sits on ``ref``'s."""
    from humo import kinematics as kin

    a = np.concatenate([kin.contact_points(model, q, s) for s in support]).mean(0)
    b = np.concatenate([kin.contact_points(model, ref, s) for s in support]).mean(0)
    q = q.copy()
    q[:2] += (b - a)[:2]
    return q


def dev_scene(name: str, model) -> DevScene:
    feet = ("lfoot", "rfoot")
    stand, bend, crouch = model.posture("stand"), model.posture("bend"), model.posture("crouch")
    if name == "dev_open":
        return DevScene(name, stand, _align_feet(model, bend, stand, feet), feet, feet)
    if name == "dev_table":
        # Head 6 cm under the table top in the squat: it must come out backwards before
        # rising, with a wall 20 cm behind the hands.
        boxes = ((np.array([0.3, -0.7, 1.10]), np.array([1.3, 0.7, 1.14])),
                 (np.array([-0.45, -1.0, 0.0]), np.array([-0.40, 1.0, 2.0])))
        return DevScene(name, crouch, _align_feet(model, stand, crouch, feet), feet, feet, boxes)
    if name == "dev_walk":
        goal = bend.copy()
        goal[0] += 1.2
        return DevScene(name, stand, goal, feet, feet, locomotion="walk",
                        bounds=(np.array([-0.3, -0.5, 0.3]), np.array([1.6, 0.5, 1.1])))
    raise SystemExit(f"error: no development scene {name!r}; available: {', '.join(DEV_SCENES)}")


def load_scene(name: str, base):
    """(scene, checker, checker build seconds) for a real scene name or path, or a dev scene."""
    if name in DEV_SCENES:
        sc = dev_scene(name, base)
        return sc, BoxChecker(base, sc.boxes), 0.0
    from humo import scene as scene_mod
    from humo.collision import Checker

    sc = scene_mod.load(common.scene_path(name))
    t0 = time.perf_counter()
    checker = Checker(sc, sc.model(base))
    return sc, checker, time.perf_counter() - t0


def _scene_problem(name: str) -> str:
    """Why ``name`` cannot be run ('' when it can)."""
    if name in DEV_SCENES:
        return ""
    path = common.scene_path(name)
    if not path.exists():
        known = common.scene_names() + DEV_SCENES
        return f"{path}: no such scene file; available: {', '.join(known)}"
    try:
        import humo.collision  # noqa: F401
        import humo.scene  # noqa: F401
    except ImportError:
        return f"{path}: needs humo.scene and humo.collision, which this checkout lacks (try --dev)"
    return ""


def real_scenes_available() -> bool:
    try:
        import humo.collision  # noqa: F401
        import humo.scene  # noqa: F401
    except ImportError:
        return False
    return all((REPO / "scenes" / f"{s}.yaml").exists() for s in REAL_SCENES)


# ------------------------------------------------------------------------------------------
# One job (in its own process)
# ------------------------------------------------------------------------------------------
def run_job(planner: str, scene_name: str, seed: int, limit: float, settings: dict | None = None) -> dict:
    import ompl_whole_body as owb
    from humo import model as model_mod
    from humo.motion.metric import travel_weights
    from humo.plan.planner import PlannerConfig
    from humo.plan.spaces import StepContext

    base = model_mod.load()
    sc, raw_checker, build = load_scene(scene_name, base)
    model = sc.model(base)
    checker = owb.CountingChecker(raw_checker)
    cfg = PlannerConfig()
    res = cfg.resolution or float(getattr(raw_checker, "resolution", 0.02))
    out = {"planner": planner, "scene": scene_name, "seed": seed, "build": build}
    if planner == "humo":
        from humo.errors import PlanningFailed
        from humo.plan.planner import plan

        t0 = time.perf_counter()
        try:
            r = plan(sc, base, seed=seed, time_limit=limit, checker=checker)
            ok, failure = True, ""
        except PlanningFailed as e:
            r, ok, failure = None, False, str(e)
        out.update(ok=ok, seconds=time.perf_counter() - t0, failure=failure)
        if ok:
            out["search_seconds"] = r.stats["seconds"].get("planning", float("nan"))
            Qa = r.q[r.phase == 1]
            ctx = StepContext(model, raw_checker, tuple(sc.goal_support), Qa[0], cfg.margin, res,
                              travel_weights(model))
            out["verified"], out["verified_points"] = owb.verify_path(ctx, Qa)
    else:
        r = owb.plan_whole_body(sc, base, seed=seed, time_limit=limit, checker=checker,
                                settings=owb.OmplSettings(**(settings or {})))
        out.update(ok=r.solved, seconds=r.seconds, failure=r.failure, counters=r.counters.as_dict(),
                   phases=[{"name": p.name, "dims": p.dims, "solved": p.solved, "seconds": p.seconds,
                            "status": p.status} for p in r.phases])
        if r.solved:
            verdicts, points = [], 0
            for (name, ctx, walk), ph in zip(r.contexts, r.phases):
                ctx_raw = StepContext(ctx.model, raw_checker, ctx.support, ctx.anchor, ctx.margin,
                                      ctx.resolution, ctx.weights, ctx.balance)
                v, n = owb.verify_path(ctx_raw, ph.path, walk.validate if walk is not None else None)
                verdicts.append(v)
                points += n
            out["verified"], out["verified_points"] = all(verdicts), points
        if r.contexts:
            out["unit_costs"] = unit_costs(r.contexts[-1][1], raw_checker, seed)
    out.update(checked=checker.configurations, collision_calls=checker.calls, collision_seconds=checker.seconds)
    return out


def unit_costs(ctx, raw_checker, seed: int, batch: int = 256, single: int = 40) -> dict:
    """Seconds per configuration of humo's validity check and of the feet constraint
    (function + Jacobian), called one configuration at a time (as OMPL does) and in a batch
    of ``batch`` (as humo does), on configurations near the anchor."""
    import ompl_whole_body as owb
    from humo.motion import ik
    from humo.plan.spaces import StepContext, check_configurations

    ctx = StepContext(ctx.model, raw_checker, ctx.support, ctx.anchor, ctx.margin, ctx.resolution, ctx.weights,
                      ctx.balance)
    rng = np.random.default_rng(seed)
    Q = ctx.model.clip(ctx.anchor + rng.normal(0.0, 0.1, size=(batch, ctx.anchor.size)))
    if ctx.support:
        Q = ik.solve(ctx.model, Q, hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, Q.shape),
                     iterations=20).q
    res = owb.FeetResidual(ctx.model, ctx.support, ctx.anchor)

    def per(fn, n):
        t0 = time.perf_counter()
        fn()
        return (time.perf_counter() - t0) / n

    check_configurations(ctx, Q[:1], None)  # warm caches
    c_single = per(lambda: [check_configurations(ctx, q[None], None) for q in Q[:single]], single)
    c_batch = per(lambda: check_configurations(ctx, Q, None), batch)
    out = {"check_single": c_single, "check_batch": c_batch}
    if ctx.support:
        out["f_single"] = per(lambda: [res.residual1(q + 1e-9) for q in Q[:single]], single)
        out["j_single"] = per(lambda: [res.jacobian1(q + 2e-9) for q in Q[:single]], single)
        out["f_batch"] = per(lambda: res.residual(Q), batch)
        out["j_batch"] = per(lambda: res.jacobian(Q), batch)
    return out


def _worker(argv) -> None:
    planner, scene_name, seed, limit = argv[0], argv[1], int(argv[2]), float(argv[3])
    settings = json.loads(argv[4]) if len(argv) > 4 else {}
    sys.path.insert(0, str(HERE))
    try:
        out = run_job(planner, scene_name, seed, limit, settings)
    except Exception as e:  # reported as a failed job, with the reason
        import traceback

        traceback.print_exc()
        out = {"planner": planner, "scene": scene_name, "seed": seed, "ok": False, "error": repr(e)}
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # skip interpreter teardown: nanobind's leak report is noise here


def launch(job) -> dict:
    planner, scene_name, seed, limit, settings = job
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", planner, scene_name, str(seed), str(limit),
           json.dumps(settings)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=3 * limit + 300, cwd=HERE)
    except subprocess.TimeoutExpired:
        return {"planner": planner, "scene": scene_name, "seed": seed, "ok": False, "error": "job timed out"}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        err = [ln for ln in p.stderr.splitlines() if "leaked" not in ln and "nanobind" not in ln]
        return {"planner": planner, "scene": scene_name, "seed": seed, "ok": False,
                "error": f"worker exit {p.returncode}: {' | '.join(err[-3:])}"}
    out = json.loads(lines[-1])
    if "error" in out:
        sys.stderr.write(f"{planner} {scene_name} seed {seed}: {out['error']}\n")
    return out


# ------------------------------------------------------------------------------------------
# Tables
# ------------------------------------------------------------------------------------------
def _label(scene: str) -> str:
    return Path(scene).stem if scene.endswith(".yaml") else scene


def _median(xs):
    return statistics.median(xs) if xs else float("nan")


def _rate(rs, ok=lambda r: bool(r.get("ok"))):
    if not rs:
        return "-"
    n = sum(ok(r) for r in rs)
    return f"{100 * n / len(rs):.0f}% ({n}/{len(rs)})"


def _fmt_s(x):
    return "-" if x != x else (f"{x:.2f} s" if x < 100 else f"{x:.0f} s")


def print_tables(results: list[dict], scenes, seeds: int, limit: float, jobs: int, factor: float = 1.0) -> None:
    """The comparison table, where the time goes, and OMPL's callbacks.  OMPL ran with
    ``factor * limit`` seconds: its success counts only runs done within ``limit`` of wall
    time, and (estimate) within ``limit`` of batched-equivalent time."""
    by = {(s, p): [r for r in results if r["scene"] == s and r["planner"] == p] for s in scenes for p in ("humo", "ompl")}

    def ompl_ok(r):
        return bool(r.get("ok")) and r["seconds"] <= (limit if factor > 1 else np.inf)

    print(f"\n## humo decomposition vs OMPL RRT-Connect on the whole body: {seeds} seeds per scene, "
          f"{limit:.0f} s limit each, {jobs} processes")
    print(f"machine: {common.machine()}\n")
    head = ("scene", "humo success", "humo median", "OMPL success", "OMPL median", "ratio (OMPL / humo)",
            "humo search median", "OMPL / humo search", "OMPL success at batched cost (est.)")
    rows = []
    for s in scenes:
        h, o = by[(s, "humo")], by[(s, "ompl")]
        th = _median([r["seconds"] for r in h if r.get("ok")])
        ts = _median([r["search_seconds"] for r in h if r.get("ok")])
        to = _median([r["seconds"] for r in o if ompl_ok(r)])
        if th == th and to == to:
            ratio, ratio_s = f"{to / th:.2f}x", f"{to / ts:.2f}x"
        elif th == th and o:
            ratio, ratio_s = f">= {limit / th:.1f}x (OMPL: no path)", f">= {limit / ts:.1f}x"
        elif to == to:
            ratio = ratio_s = "humo: no path" if h else "-"
        else:
            ratio = ratio_s = "-"
        eq = [bool(r.get("ok")) and _batched_equivalent(r) <= limit for r in o]
        eq_s = f"{100 * sum(eq) / len(eq):.0f}% ({sum(eq)}/{len(eq)})" if o else "-"
        rows.append((_label(s), _rate(h), _fmt_s(th), _rate(o, ompl_ok), _fmt_s(to), ratio, _fmt_s(ts), ratio_s, eq_s))
    _print(head, rows)
    print("\nhumo median: the whole `plan` call (search, shortcuts, smoothing, timing and ZMP pass); "
          "humo search: its decomposition phases only (shortcuts included), the like-for-like figure for OMPL, "
          "which neither smooths nor times its path.  Ratios above 1: humo is faster.")

    print("\n## where the time goes (medians over the runs of each scene)\n")
    head = ("scene", "planner", "configs checked", "checks/s", "collision share", "paths verified")
    rows = []
    for s in scenes:
        for p in ("humo", "ompl"):
            rs = [r for r in by[(s, p)] if "checked" in r]
            if not rs:
                continue
            ver = [r for r in rs if r.get("ok")]
            rows.append((_label(s), p, f"{_median([r['checked'] for r in rs]):,.0f}",
                         f"{_median([r['checked'] / max(r['seconds'], 1e-9) for r in rs]):,.0f}",
                         f"{100 * _median([r['collision_seconds'] / max(r['seconds'], 1e-9) for r in rs]):.0f}%",
                         f"{sum(bool(r.get('verified')) for r in ver)}/{len(ver)}"))
    _print(head, rows)

    print("\n## OMPL's Python callbacks, and OMPL at humo's batched per-configuration cost (estimate)\n")
    head = ("scene", "isValid calls", "ms / isValid", "constraint f / J evals", "projections (failed)",
            "share in callbacks", "batched-equivalent (all runs)", "solved runs: batched-eq. vs humo")
    rows = []
    for s in scenes:
        rs = [r for r in by[(s, "ompl")] if "counters" in r]
        if not rs:
            continue
        c = [r["counters"] for r in rs]
        eq_ok = [_batched_equivalent(r) for r in rs if r.get("ok")]
        th = _median([r["seconds"] for r in by[(s, "humo")] if r.get("ok")])
        e_med = _median(eq_ok)
        e_all = _median([_batched_equivalent(r) for r in rs])
        rows.append((_label(s), f"{_median([x['valid_calls'] for x in c]):,.0f}",
                     f"{1e3 * _median([x['valid_seconds'] / max(x['valid_calls'], 1) for x in c]):.2f}",
                     f"{_median([x['function_calls'] for x in c]):,.0f} / {_median([x['jacobian_calls'] for x in c]):,.0f}",
                     f"{_median([x['projections'] for x in c]):,.0f} "
                     f"({100 * _median([x['projection_failures'] / max(x['projections'], 1) for x in c]):.0f}%)",
                     f"{100 * _median([(x['valid_seconds'] + x['constraint_seconds']) / max(r['seconds'], 1e-9) for x, r in zip(c, rs)]):.0f}%",
                     f"{_fmt_s(e_all)} of {_fmt_s(_median([r['seconds'] for r in rs]))}",
                     f"{_fmt_s(e_med)} = {e_med / th:.2f}x" if th == th and e_med == e_med else "-"))
    _print(head, rows)
    unit = [r["unit_costs"] for r in results if "unit_costs" in r]
    if unit:
        u = {k: _median([x[k] for x in unit if k in x]) for k in unit[0]}
        print(f"\nper configuration: humo's check {1e6 * u['check_single']:.0f} us alone, "
              f"{1e6 * u['check_batch']:.0f} us in a batch of 256"
              + (f"; feet constraint f + J {1e6 * (u['f_single'] + u['j_single']):.0f} us alone, "
                 f"{1e6 * (u['f_batch'] + u['j_batch']):.0f} us batched" if "f_single" in u else ""))
    print("batched-equivalent: OMPL's time with each isValid and constraint call at the batched cost "
          "(its tree search unchanged); an estimate of what batching would buy it, not a run.")
    if factor > 1:
        print(f"OMPL ran with {factor:g} x the limit ({factor * limit:.0f} s); its success counts runs within "
              f"{limit:.0f} s (wall) or {limit:.0f} s of batched-equivalent time.")
    for r in results:
        if "error" in r:
            print(f"job error: {r['planner']} {_label(r['scene'])} seed {r['seed']}: {r['error']}")


def _batched_equivalent(r: dict) -> float:
    c, u = r["counters"], r.get("unit_costs", {})
    if not u:
        return float("nan")
    t = r["seconds"] - c["valid_seconds"] - c["constraint_seconds"] + c["valid_calls"] * u["check_batch"]
    if "f_batch" in u:
        t += c["function_calls"] * u["f_batch"] + c["jacobian_calls"] * u["j_batch"]
    return max(t, 0.0)


def _print(head, rows):
    w = [max(len(str(x)) for x in col) for col in zip(head, *rows)] if rows else [len(h) for h in head]
    print(" | ".join(h.ljust(w[i]) for i, h in enumerate(head)))
    print("-|-".join("-" * x for x in w))
    for r in rows:
        print(" | ".join(str(c).ljust(w[i]) for i, c in enumerate(r)))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        _worker(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", nargs="*", default=None, help="scene names or YAML paths")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--dev", action="store_true", help="the development scenes (box checker)")
    ap.add_argument("--json", type=Path, help="also write every job's record here")
    ap.add_argument("--md", type=Path, help="also write the tables (Markdown) here")
    ap.add_argument("--from-json", type=Path, help="print the tables of a run saved with --json (no planning)")
    ap.add_argument("--ompl-range", type=float, default=0.5,
                    help="RRT-Connect range [m of body travel] (default 0.5; 0: OMPL's own, 0.2 x the extent)")
    ap.add_argument("--ompl-intermediate", action="store_true",
                    help="RRT-Connect keeps the intermediate states of each motion in its trees")
    ap.add_argument("--planners", nargs="*", default=["humo", "ompl"], choices=["humo", "ompl"])
    ap.add_argument("--ompl-time-factor", type=float, default=1.0,
                    help="run OMPL with this many times the limit, to see whether it would succeed at "
                         "batched cost (its success still counts only runs within the limit)")
    a = ap.parse_args(argv)
    try:
        import ompl  # noqa: F401
    except ImportError:  # a benchmark to skip, not a failure of `make bench`
        print("bench_ompl: skipped, the ompl package is not installed (pip install 'ompl>=2.0.1')")
        return 0
    if a.from_json:
        results = json.loads(a.from_json.read_text())
        scenes = list(dict.fromkeys(r["scene"] for r in results))
        seeds = len({r["seed"] for r in results})
        print_tables(results, scenes, seeds, a.time_limit, a.jobs, max(a.ompl_time_factor, 1.0))
        return 0
    if a.scenes:
        scenes = a.scenes
    elif a.dev or not real_scenes_available():
        if not a.dev:
            print("note: scenes/*.yaml or humo.scene/humo.collision missing: running the development scenes",
                  file=sys.stderr)
        scenes = DEV_SCENES
    else:
        scenes = REAL_SCENES + [s for s in EXTRA_SCENES if common.scene_path(s).exists()]
    settings = {"range": a.ompl_range or None, "intermediate_states": a.ompl_intermediate}
    for s in scenes:
        problem = _scene_problem(s)
        if problem:
            print(f"error: {problem}", file=sys.stderr)
            return 2
    factor = max(a.ompl_time_factor, 1.0)
    jobs = [(p, s, seed, a.time_limit * (factor if p == "ompl" else 1.0), settings)
            for s in scenes for seed in range(a.seeds) for p in a.planners]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        results = list(ex.map(launch, jobs))
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(results, indent=1))
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_tables(results, scenes, a.seeds, a.time_limit, a.jobs, factor)
        print(f"OMPL settings: range {a.ompl_range or 'OMPL default'} m, intermediate states {a.ompl_intermediate}")
        print(f"\nwall time {time.perf_counter() - t0:.0f} s")
    print(buf.getvalue(), end="")
    if a.md:
        a.md.parent.mkdir(parents=True, exist_ok=True)
        a.md.write_text(buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
