"""How planning and criteria time grow with the scene's triangle count, and mapping and PS
time with the mocap database's size (issue 15, "Scale"); peak memory per case.

    python benchmarks/bench_scaling.py [--factors 1,4,16] [--db-factors 1,4,16] [--seed 0]
                                       [--cmu DIR] [--mem-limit-gb 8] [--out DIR] [--json F]
                                       [--png docs/img/scaling.png]

1. Triangles.  scenes/walk_bend.yaml refined into a temporary folder, 1x, 4x and 16x its
   triangles with the same geometry: every obstacle's tessellation parameters raised
   (:func:`refine`: ``detail``, ``flat`` and ``count`` by sqrt(k), ``sections`` by k).  Per
   case, in its own process: scene load, collision setup (distance field cold, a fresh
   cache), ``humo.plan.planner.plan`` on a fixed seed (its own search: seconds and
   configurations checked), and the criteria stage (CLR, PS, TV) on one fixed motion, the 1x
   case's MAP, so that every case scores the same frames.  The scene loader refuses more
   than ``humo.scene.loader.MAX_TRIANGLES`` (2,000,000); the child raises that cap for a case
   above it and the table says so (``humo plan`` itself would refuse that scene).
2. Mocap database.  ../shared/cmu indexed once (``humo mocap index``), then 1x, 4x and 16x its
   frames by repeating every clip under other names and clustering the result again
   (``humo.mocap.database.build``, what ``humo mocap index`` does on a folder of symlinked
   copies, minus the retargeting).  Per case: the mapping stage on the 1x HMP and the
   criteria stage on its MAP; also PS with the *kept postures* repeated k times (repeated
   frames fall into the postures they repeat, so the clustered database does not grow).
3. Peak memory: every case runs in a child process under ``RLIMIT_AS`` (``--mem-limit-gb``),
   its maximum resident set size from ``os.wait4``; target under 2 GB.  A case that exceeds
   the limit (MemoryError or killed) or ``--case-timeout`` is reported as such.

Prints a table per study, a fitted exponent per curve (time ~ size^b, least squares in
log-log) with one sentence each, the load average, and writes ``--png`` and ``--json``.
``--from-json RUN.json [--merge OTHER.json]`` prints and plots saved runs without measuring:
a case that stopped in RUN (say 16x at the 8 GB limit) is shown from OTHER where it finished
there (say ``--factors 16 --db-factors '' --mem-limit-gb 16``), its status naming both.
About 4 minutes on 2 cores (the 16x scene alone, under a 16 GB limit: 2.3 minutes).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import common

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
TARGET_GB = 2.0
REPEAT = 5  # the criteria and mapping stages (about a second or less): best of this many
WALK_BEND = ROOT / "scenes" / "walk_bend.yaml"

#: Tessellation parameters by how they multiply the triangle count: a surface grid
#: (``detail``, ``flat``, ``count``: triangles ~ n^2) or a ring (``sections``: ~ n).
GRID_PARAMS = ("detail", "flat", "count")
RING_PARAMS = ("sections",)
#: The scene loader's bound on every integer parameter (humo/scene/loader.py ``_params``).  A
#: cylinder's 96 or 128 sections times 16 pass it; they are held at it (Walk & Bend's two
#: cylinders are 0.25 % of its triangles, so the total stays ~16x).
MAX_INT_PARAM = 512


# -- pure helpers (tests/benchmarks/test_scaling.py) -------------------------------------------
def refine_params(kind: str, params: dict, factor: int) -> dict:
    """An obstacle's ``params`` with its tessellation raised ~``factor`` x in triangles, the
    geometry unchanged.  Parameters the YAML leaves out take the generator's default; none
    goes above the loader's bound ``MAX_INT_PARAM``."""
    from humo.scene import loader

    if factor == 1:
        return dict(params)
    spec = loader.PRIMITIVES[kind][1]
    lin = math.sqrt(factor)
    out = dict(params)
    for name, (_, default) in spec.items():
        value = params.get(name, default)
        if name in GRID_PARAMS and isinstance(value, int):
            out[name] = min(MAX_INT_PARAM, max(1, int(round(value * lin))))
        elif name in RING_PARAMS and isinstance(value, int):
            out[name] = min(MAX_INT_PARAM, int(value * factor))
        elif name == "subdivisions" and isinstance(value, int):
            out[name] = min(MAX_INT_PARAM, value + int(round(math.log(factor, 4))))
    return out


def estimate_triangles(doc: dict) -> int:
    """Upper bound of a scene document's triangles from ``humo.scene.primitives.TRIANGLES``."""
    from humo.scene import loader, primitives

    total = 0
    for ob in doc["obstacles"]:
        spec = loader.PRIMITIVES[ob["type"]][1]
        full = {k: d for k, (_, d) in spec.items() if d is not None} | dict(ob.get("params") or {})
        total += primitives.TRIANGLES[ob["type"]](**full)
    return total


def refine(doc: dict, factor: int) -> dict:
    """A scene document (parsed YAML) with every generated obstacle refined ``factor`` x."""
    out = dict(doc)
    obs = []
    for ob in doc["obstacles"]:
        ob = dict(ob)
        if ob["type"] != "mesh":
            ob["params"] = refine_params(ob["type"], dict(ob.get("params") or {}), factor)
        obs.append(ob)
    out["obstacles"] = obs
    out["name"] = f"{doc['name']}_x{factor}"
    return out


def fit_exponent(sizes, seconds) -> float:
    """b of seconds ~ a * size^b, least squares on log-log; nan with fewer than two finite,
    positive points or a single size."""
    x, y = np.asarray(sizes, float), np.asarray(seconds, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if ok.sum() < 2 or np.ptp(np.log(x[ok])) == 0:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def growth_sentence(what: str, unit: str, sizes, seconds) -> str:
    """One sentence on how ``seconds`` grows with ``sizes``."""
    pts = [(s, t) for s, t in zip(sizes, seconds) if t is not None and np.isfinite(t) and t > 0]
    if len(pts) < 2:
        return f"{what}: fewer than two measured cases, no fit."
    b = fit_exponent(*zip(*pts))
    (s0, t0), (s1, t1) = pts[0], pts[-1]
    if b < -0.2:
        kind = "falls (timing noise: the work does not shrink)"
    elif b < 0.2:
        kind = "about flat"
    elif b < 0.8:
        kind = "sublinear"
    elif b < 1.2:
        kind = "about linear"
    else:
        kind = "superlinear"
    return (f"{what}: {kind}, time ~ size^{b:.2f} ({t0:.3g} s at {s0:,.0f} {unit} -> {t1:.3g} s at "
            f"{s1:,.0f} {unit}, {s1 / s0:.1f}x the size, {t1 / t0:.2f}x the time).")


# -- children ------------------------------------------------------------------------------
def _limit_memory(gb: float):
    def apply():
        b = int(gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (b, b))
    return apply


def run_case(spec: dict, mem_gb: float, timeout: float, env: dict) -> dict:
    """Run one case (``spec``) in a child under RLIMIT_AS; its result with ``peak_mb`` and
    ``status`` ("ok", "memory limit", "timeout", "failed: ...")."""
    res_path = Path(spec["result"])
    res_path.unlink(missing_ok=True)
    err_path = res_path.with_suffix(".err")
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    with open(err_path, "w") as err:
        p = subprocess.Popen([sys.executable, __file__, "--child", json.dumps(spec)], stdout=err, stderr=err,
                             env=env, preexec_fn=_limit_memory(mem_gb), cwd=ROOT)
        status = None
        while True:
            pid, code, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - t0 > timeout:
                p.send_signal(signal.SIGKILL)
                pid, code, ru = os.wait4(p.pid, 0)
                status = f"timeout ({timeout:.0f} s)"
                break
            time.sleep(0.2)
    p.returncode = 0  # reaped by wait4
    wall = time.perf_counter() - t0
    out = json.loads(res_path.read_text()) if res_path.exists() else {}
    tail = err_path.read_text()[-1500:]
    if status is None:
        if os.WIFEXITED(code) and os.WEXITSTATUS(code) == 0 and out:
            status = "ok"
        elif "MemoryError" in tail or "bad_alloc" in tail or "Cannot allocate" in tail or \
                (os.WIFSIGNALED(code) and os.WTERMSIG(code) in (signal.SIGSEGV, signal.SIGABRT, signal.SIGKILL)):
            status = f"memory limit ({mem_gb:g} GB address space)" if "Memory" in tail or "alloc" in tail \
                else f"killed by signal {os.WTERMSIG(code)} (memory limit {mem_gb:g} GB?)"
        else:
            last = [ln for ln in tail.strip().splitlines() if ln.strip()]
            status = "failed: " + (last[-1][:200] if last else f"exit {code}")
    if status != "ok" and out.get("stage"):
        status += f", during {out['stage']}"
    out.setdefault("mode", spec["mode"])
    out.update(status=status, wall=wall,
               peak_mb=ru.ru_maxrss / 1024, load=[load0, os.getloadavg()[0]])
    return out


def _child(spec: dict) -> None:
    """One case, in this process; writes its figures to ``spec["result"]`` as it goes."""
    logging_setup()
    from humo import model as model_mod
    from humo import scene as scene_mod
    from humo.blend import settings as blend_settings
    from humo.blend.stages import criteria_stage, map_stage
    from humo.collision import Checker
    from humo.context import Context
    from humo.io import artifacts
    from humo.scene import loader

    out: dict = {"mode": spec["mode"]}
    res_path = Path(spec["result"])

    def dump():
        res_path.write_text(json.dumps(out, indent=1) + "\n")

    def stage(what):  # so that a case killed part-way says where
        out["stage"] = what
        dump()

    if spec.get("raise_cap"):
        loader.MAX_TRIANGLES = int(spec["raise_cap"])
    base = model_mod.load()
    stage("the scene load")
    t0 = time.perf_counter()
    sc = scene_mod.load(spec["scene"], base)
    out["load_s"] = time.perf_counter() - t0
    out["triangles"] = int(sum(len(o.mesh.faces) for o in sc.obstacles))
    rss_load = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # peak so far [MB]
    stage("the collision setup")
    t0 = time.perf_counter()
    model = sc.model(base)
    checker = Checker(sc, model)
    out["setup_s"] = time.perf_counter() - t0
    out["rss_mb"] = {"load": rss_load, "setup": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    dump()
    ctx = Context(Path(spec["scene"]), sc, base, model, _checker=checker)
    cfg = blend_settings.load()
    seed = int(spec["seed"])

    def criteria(art):
        """The criteria stage, best of REPEAT (each with the same seed, so the same work)."""
        best = None
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            c = criteria_stage(art, ctx, db, spec["db"], cfg, np.random.default_rng(seed))
            r = {"criteria_s": time.perf_counter() - t0, **{k: float(c.meta["seconds"][k]) for k in ("clr", "ps", "tv")}}
            best = r if best is None else {k: min(best[k], r[k]) for k in r}
        return best

    def rss():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    if spec["mode"] == "scene":
        from humo.errors import PlanningFailed
        from humo.io.artifacts import Artifact, make_meta
        from humo.plan.planner import plan

        stage("planning")
        t0 = time.perf_counter()
        try:
            res = plan(sc, base, seed=seed, time_limit=float(spec["time_limit"]), checker=checker)
        except PlanningFailed as exc:
            out.update(plan_s=time.perf_counter() - t0, plan_ok=False, plan_error=str(exc)[:200])
            res = None
        else:
            s = res.stats["seconds"]
            out.update(plan_s=time.perf_counter() - t0, plan_ok=True, planning_s=float(s["planning"]),
                       checked=int(sum(p.get("checked", 0) for p in res.stats["phases"])), frames=len(res.q))
        out["rss_mb"]["plan"] = rss()
        dump()
        stage("mapping" if spec.get("save") else "criteria")
        db = ctx.database(spec["db"])
        if spec.get("save") and res is not None:
            meta = make_meta(scene_path=spec["scene"], model=base, seed=seed, seconds=res.stats["seconds"],
                             planner=res.stats)
            hmp = Artifact("HMP", res.q, res.t, meta, {"s": res.s, "phase": res.phase})
            artifacts.save(spec["save"] + "/hmp.npz", hmp)
            artifacts.save(spec["save"] + "/map.npz", map_stage(hmp, ctx, db, spec["db"], cfg))
        fixed = spec.get("fixed_map") or (spec["save"] + "/map.npz" if spec.get("save") else None)
        if fixed and Path(fixed).exists():
            stage("criteria")
            out.update(criteria(artifacts.load(fixed, "MAP")))
            out["rss_mb"]["criteria"] = rss()
    else:  # "mocap": the database repeated k times
        from humo.blend.criteria import posture_similarity
        from humo.mocap import load_database
        from humo.mocap.database import PostureDB, build
        from humo.mocap.database import Clip

        k = int(spec["factor"])
        stage("the database build")
        db1 = load_database(spec["db"], model)
        t0 = time.perf_counter()
        clips = [Clip(c.name if r == 0 else f"{c.name}~{r}", c.source, c.fps, c.q, c.bad)
                 for r in range(k) for c in db1.clips]
        db = build(clips, model, threshold=db1.threshold, meta=dict(db1.meta))  # at 1x too: the same work per frame
        out["index_s"] = time.perf_counter() - t0
        out["frames"] = int(db.n_frames)
        out["postures"] = int(sum(len(p) for p in db.postures.values()))
        dump()
        hmp = artifacts.load(spec["hmp"], "HMP")
        stage("mapping")
        best = []
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            mapped = map_stage(hmp, ctx, db, spec["db"], cfg)
            best.append((time.perf_counter() - t0, float(mapped.meta["seconds"]["search_mapping"])))
        out["map_s"], out["search_mapping"] = min(best)
        dump()
        stage("criteria")
        out.update(criteria(mapped))
        stage("PS with the postures repeated")
        tiled = PostureDB(db1.clips, {c: np.tile(p, (k, 1)) for c, p in db1.postures.items()},
                          {c: np.tile(n, k) for c, n in db1.counts.items()},
                          {c: np.tile(s, (k, 1)) for c, s in db1.source.items()}, db1.threshold, db1.meta)
        best = float("inf")
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            posture_similarity(model, tiled, mapped.q, cfg.criteria.ps)
            best = min(best, time.perf_counter() - t0)
        out["ps_tiled_s"] = best
        out["postures_tiled"] = int(sum(len(p) for p in tiled.postures.values()))
    out.pop("stage")
    dump()


def logging_setup() -> None:
    import logging

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")


# -- the study -----------------------------------------------------------------------------
def _fmt(v, spec=".2f"):
    return "–" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, spec)


def _mem(c):
    return f"{c['peak_mb']:,.0f}" + ("" if c["peak_mb"] < TARGET_GB * 1024 else " (over 2 GB)")


def _axis(ax, cases: list[dict], size_key: str, label: str) -> None:
    """Log axes with a tick at each case ("1x\n365k"), the peak memory per case under the
    label, and a dotted line where a case did not finish."""
    from matplotlib.ticker import NullFormatter, NullLocator

    sizes = [(c.get(size_key) or c.get("estimate"), c["factor"]) for c in cases]
    sizes = [(x, k) for x, k in sizes if x]
    ax.set(xscale="log", yscale="log", ylabel="seconds")
    if sizes:
        ax.set_xticks([x for x, _ in sizes], [f"{k}x\n{x / 1e3:,.0f}k" for x, k in sizes])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.xaxis.set_minor_formatter(NullFormatter())
        lo, hi = min(x for x, _ in sizes), max(x for x, _ in sizes)
        ax.set_xlim(lo / 1.5, hi * 1.5)
    def note(c):
        if c["status"] == "ok":
            return ""
        return " (separate run, higher limit)" if c["status"].startswith("ok") else " (stopped)"

    ax.set_xlabel(label + "\npeak memory: " + ", ".join(f"{c['factor']}x {c['peak_mb']:,.0f} MB{note(c)}"
                                                         for c in cases), fontsize=9)
    for c in cases:
        x = c.get(size_key) or c.get("estimate")
        if not c["status"].startswith("ok") and x:
            ax.axvline(x, color="grey", ls=":")
            short = c["status"].split(",")[0].replace(" address space", "")
            ax.text(x, 0.5, f"{c['factor']}x: {short}\n{c['status'].split(', ', 1)[-1]} ", fontsize=7, rotation=90,
                    transform=ax.get_xaxis_transform(), va="center", ha="right")


def plot(path: Path, tri: list[dict], mocap: list[dict], title: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 5.0), dpi=110)
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    series1 = [("planning (search)", "planning_s", "o-"), ("collision setup (cold)", "setup_s", "s--"),
               ("CLR", "clr", "^-"), ("criteria stage", "criteria_s", "d-")]
    for label, key, style in series1:
        pts = [(c["triangles"], c[key]) for c in tri if c.get(key)]
        if pts:
            b = fit_exponent(*zip(*pts))
            ax1.plot(*zip(*pts), style, label=f"{label} (b = {b:.2f})")
    _axis(ax1, tri, "triangles", "scene triangles (Walk & Bend refined)")
    ax1.set_title("time against triangles (time ~ size^b)", fontsize=10)
    series2 = [("search & mapping", "search_mapping", "o-"), ("PS (clips repeated)", "ps", "^-"),
               ("PS (postures repeated)", "ps_tiled_s", "v--"), ("re-clustering", "index_s", "s:")]
    for label, key, style in series2:
        pts = [(c["frames"], c[key]) for c in mocap if c.get(key)]
        if pts:
            b = fit_exponent(*zip(*pts))
            ax2.plot(*zip(*pts), style, label=f"{label} (b = {b:.2f})")
    _axis(ax2, mocap, "frames", "mocap database frames (../shared/cmu repeated)")
    ax2.set_title("time against database size (time ~ size^b)", fontsize=10)
    for ax in (ax1, ax2):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def merge_runs(tri: list[dict], mocap: list[dict], other: dict) -> tuple[list[dict], list[dict]]:
    """``tri`` and ``mocap`` with each case that did not finish replaced by the same factor's
    finished case of ``other`` (a saved run, e.g. under a higher memory limit), its status
    naming both runs."""
    def merged(cases, extra):
        done = {c["factor"]: c for c in extra if c["status"] == "ok"}
        out = []
        for c in cases:
            o = done.get(c["factor"])
            if c["status"] != "ok" and o is not None:
                o = {**o, "status": f"ok in a separate run under RLIMIT_AS {other['mem_limit_gb']:g} GB "
                                    f"(in this run: {c['status']})"}
                out.append(o)
            else:
                out.append(c)
        return out

    return merged(tri, other.get("triangles", [])), merged(mocap, other.get("mocap", []))


def report(tri: list[dict], mocap: list[dict], info: dict) -> None:
    """Print the tables and the growth sentences of one run (``info``: the run's settings)."""
    ls, le = info["load_start"], info["load_end"]
    top = lambda cases: max((c["factor"] for c in cases), default=1)  # noqa: E731
    print(f"\n## Scaling: Walk & Bend refined 1x..{top(tri)}x in triangles, ../shared/cmu repeated "
          f"1x..{top(mocap)}x in frames")
    print(f"`{info['command']}`\n\nmachine: {info['machine']} ({info['cores']} usable); load average at the start "
          f"{ls[0]:.2f} (1 min), {ls[1]:.2f} (5 min), at the end {le[0]:.2f}; {info['seconds']:.0f} s in all; every "
          f"case in its own process under RLIMIT_AS {info['mem_limit_gb']:g} GB; seed {info['seed']}, plan time limit "
          f"{info['time_limit']:g} s\n")
    if tri:
        print("| triangles | x | load [s] | collision setup, cold [s] | plan [s] | planning (search) [s] | "
              "configs checked | µs / check | CLR [s] | PS [s] | TV [s] | criteria stage [s] | peak [MB] | "
              "load avg | status |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in tri:
            per = c["planning_s"] / c["checked"] * 1e6 if c.get("checked") and c.get("planning_s") else None
            plan_s = _fmt(c.get("plan_s")) + ("" if c.get("plan_ok", True) else " (no plan)")
            status = c["status"] + (f"; loader cap ({info['max_triangles']:,}) raised: `humo plan` refuses this scene"
                                    if c.get("cap_raised") else "")
            print(f"| {c.get('triangles', c['estimate']):,} | {c['factor']} | {_fmt(c.get('load_s'))} | "
                  f"{_fmt(c.get('setup_s'))} | {plan_s} | {_fmt(c.get('planning_s'))} | "
                  f"{c.get('checked', '–')} | {_fmt(per, '.1f')} | {_fmt(c.get('clr'))} | {_fmt(c.get('ps'), '.3f')} | "
                  f"{_fmt(c.get('tv'), '.3f')} | {_fmt(c.get('criteria_s'))} | {_mem(c)} | "
                  f"{c['load'][0]:.1f}-{c['load'][1]:.1f} | {status} |")
        n = [c.get("triangles", c["estimate"]) for c in tri]
        print()
        for what, key in (("Collision setup (cold)", "setup_s"), ("Planning (search, fixed seed)", "planning_s"),
                          ("CLR on the fixed motion", "clr"), ("The criteria stage on the fixed motion", "criteria_s")):
            print("- " + growth_sentence(what, "triangles", n, [c.get(key) for c in tri]))
        per = [c["planning_s"] / c["checked"] if c.get("checked") and c.get("planning_s") else None for c in tri]
        print("- " + growth_sentence("Planning time per configuration checked", "triangles", n, per))
        print("\npeak memory [MB] of each triangle case after each step: " + "; ".join(
            f"{c['factor']}x " + (", ".join(f"{k} {v:,.0f}" for k, v in c.get("rss_mb", {}).items()) or "–")
            for c in tri))
    if mocap:
        print("\n| frames | x | postures (all components) | re-clustering [s] | search & mapping [s] | PS [s] | "
              "PS, postures repeated [s] (postures) | CLR [s] | TV [s] | peak [MB] | load avg | status |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in mocap:
            print(f"| {c.get('frames', 0):,} | {c['factor']} | {c.get('postures', '–')} | {_fmt(c.get('index_s'))} | "
                  f"{_fmt(c.get('search_mapping'))} | {_fmt(c.get('ps'), '.3f')} | "
                  f"{_fmt(c.get('ps_tiled_s'), '.3f')} ({c.get('postures_tiled', '–')}) | {_fmt(c.get('clr'))} | "
                  f"{_fmt(c.get('tv'), '.3f')} | {_mem(c)} | {c['load'][0]:.1f}-{c['load'][1]:.1f} | {c['status']} |")
        print(f"\n(the 1x database from `humo mocap index {info['cmu']}`: {info['index_s']:.1f} s with the retargeting; "
              "re-clustering is `humo.mocap.database.build` on the clips repeated k times)")
        n = [c.get("frames") for c in mocap]
        print()
        for what, key in (("Search & mapping", "search_mapping"), ("PS, clips repeated (the postures do not grow)", "ps"),
                          ("PS, kept postures repeated", "ps_tiled_s"), ("Re-clustering the repeated clips", "index_s")):
            print("- " + growth_sentence(what, "frames", n, [c.get(key) for c in mocap]))
    cases = tri + mocap
    if cases:
        done = [c for c in cases if c["status"].startswith("ok")] or cases  # "ok in a separate run ..." too
        worst = max(done, key=lambda c: c["peak_mb"])
        over = [c for c in cases if not c["status"].startswith("ok")]
        print(f"\npeak memory: largest of the finished cases {worst['peak_mb']:,.0f} MB ({worst['mode']} "
              f"{worst['factor']}x), target under {TARGET_GB:g} GB: "
              f"{'met' if worst['peak_mb'] < TARGET_GB * 1024 else 'NOT met'}; {len(over)} case(s) not ok"
              + (": " + "; ".join(f"{c['mode']} {c['factor']}x {c['status']}" for c in over) if over else ""))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--factors", default="1,4,16", help="triangle factors, comma separated ('' skips)")
    ap.add_argument("--db-factors", default="1,4,16", help="database factors, comma separated ('' skips)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=300.0, help="of each plan [s]")
    ap.add_argument("--case-timeout", type=float, default=1200.0, help="wall limit of each case [s]")
    ap.add_argument("--mem-limit-gb", type=float, default=8.0, help="RLIMIT_AS of each case")
    ap.add_argument("--cmu", default=str(ROOT.parent / "shared" / "cmu"))
    ap.add_argument("--out", default=None, help="keep the work here (default: a temporary folder)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--png", default=str(ROOT / "docs" / "img" / "scaling.png"), help="'' writes none")
    ap.add_argument("--from-json", default=None, help="print and plot a run saved with --json, measure nothing")
    ap.add_argument("--merge", action="append", default=[],
                    help="with --from-json: a run whose finished cases stand in for that run's stopped ones")
    args = ap.parse_args()
    if args.child:
        _child(json.loads(args.child))
        return
    if args.from_json:
        saved = json.loads(Path(args.from_json).read_text())
        tri, mocap = saved.pop("triangles"), saved.pop("mocap")
        for extra in args.merge:
            tri, mocap = merge_runs(tri, mocap, json.loads(Path(extra).read_text()))
        if args.merge:
            saved["command"] += "".join(f" (merged: {Path(m).name})" for m in args.merge)
        report(tri, mocap, saved)
        if args.png:
            plot(Path(args.png), tri, mocap, f"{saved['command']}\n{saved['machine']}, load average "
                 f"{saved['load_start'][0]:.1f} at the start")
            print(f"wrote {args.png}")
        return
    if not Path(args.cmu).exists():
        print("bench_scaling: needs ../shared/cmu; skipped")
        return
    factors = [int(x) for x in args.factors.split(",") if x]
    db_factors = [int(x) for x in args.db_factors.split(",") if x]
    work = Path(args.out or tempfile.mkdtemp(prefix="humo-bench-scaling-"))
    work.mkdir(parents=True, exist_ok=True)
    cache = work / "cache"
    shutil.rmtree(cache, ignore_errors=True)  # every case builds its distance field cold
    cache.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    env["HUMO_CACHE"] = str(cache)
    t_start = time.perf_counter()
    load_start = os.getloadavg()
    from humo.scene import loader

    db = work / "db.npz"
    t0 = time.perf_counter()
    with open(work / "index.log", "w") as log:  # its summary table, kept out of ours
        subprocess.run([str(BIN / "humo"), "-q", "mocap", "index", args.cmu, "-o", str(db)], check=True, env=env,
                       stdout=log)
    t_index = time.perf_counter() - t0
    doc = yaml.safe_load(WALK_BEND.read_text())
    base_dir = work / "x1"
    tri = []
    for k in sorted(set(factors) | ({1} if db_factors else set())):
        d = refine(doc, k)
        path = work / f"walk_bend_x{k}.yaml"
        path.write_text(f"# scenes/walk_bend.yaml refined {k}x by benchmarks/bench_scaling.py\n"
                        + yaml.safe_dump(d, sort_keys=False))
        est = estimate_triangles(d)
        cap = int(est * 1.1) if est > loader.MAX_TRIANGLES else None
        spec = {"mode": "scene", "scene": str(path), "seed": args.seed, "time_limit": args.time_limit,
                "db": str(db), "result": str(work / f"tri_x{k}.json")}
        if k == 1:
            base_dir.mkdir(exist_ok=True)
            spec["save"] = str(base_dir)
        else:
            spec["fixed_map"] = str(base_dir / "map.npz")
        if cap:
            spec["raise_cap"] = cap
        print(f"bench_scaling: triangles {k}x (estimate {est:,}) ...", file=sys.stderr, flush=True)
        r = run_case(spec, args.mem_limit_gb, args.case_timeout, env)
        r.update(factor=k, estimate=est, cap_raised=bool(cap))
        if k in factors:  # else run only for its HMP and MAP
            tri.append(r)
    mocap = []
    hmp = base_dir / "hmp.npz"
    for k in db_factors if hmp.exists() else []:
        spec = {"mode": "mocap", "scene": str(work / "walk_bend_x1.yaml"), "seed": args.seed, "db": str(db),
                "hmp": str(hmp), "factor": k, "result": str(work / f"db_x{k}.json")}
        print(f"bench_scaling: database {k}x ...", file=sys.stderr, flush=True)
        r = run_case(spec, args.mem_limit_gb, args.case_timeout, env)
        r.update(factor=k)
        mocap.append(r)

    if db_factors and not hmp.exists():
        print("bench_scaling: the 1x case gave no HMP; the database study is skipped", file=sys.stderr)
    info = {"machine": common.machine(), "cores": len(os.sched_getaffinity(0)), "load_start": list(load_start),
            "load_end": list(os.getloadavg()), "seconds": time.perf_counter() - t_start,
            "mem_limit_gb": args.mem_limit_gb, "seed": args.seed, "time_limit": args.time_limit,
            "max_triangles": loader.MAX_TRIANGLES, "cmu": args.cmu, "index_s": t_index,
            "command": "python benchmarks/bench_scaling.py " + " ".join(sys.argv[1:])}
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({**info, "triangles": tri, "mocap": mocap}, indent=1) + "\n")
    report(tri, mocap, info)
    if args.png and (tri or mocap):
        plot(Path(args.png), tri, mocap, f"{info['command']}\n{info['machine']}, load average {load_start[0]:.1f} "
             f"at the start")
        print(f"wrote {args.png}")
    print(f"work kept in {work}")


if __name__ == "__main__":
    main()
