"""`humo run` on the benchmark scenes over seeds: HMT-II against the HMP, and the time per
module beside the paper's Table 2.

    python benchmarks/bench_run.py [--seeds 3] [--jobs 2] [--out DIR] [--json FILE] [SCENE ...]

The posture database is built from ../shared/cmu *without subject 14* (everyday behaviours),
which is held out: "closer to real people" is the per-component RMS joint-angle distance of
each motion's frames to the nearest frame of subject 14's clips (which the pipeline never
saw).  Per scene it prints: HMT-II's pass rate of `humo check`; mean PS per component (HMP /
HMT-II); mean TV per elbow and knee; the held-out distance per component; the dimensionless
squared jerk after a 6 Hz low-pass (the biomechanics convention, Hogan & Sternad 2009), HMP /
HMT-II; and the seconds per Table 2 column, median over the seeds, beside the paper's with
the ratio paper / humo per column (benchmarks/table2.py; ``--json`` saves that table, with the
machine, its cores and the command).  ``make bench-table2`` runs this.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import common  # noqa: F401
import numpy as np
import table2

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCENES = ("picking", "placing", "walk_bend", "more_bending")
HELD_OUT = "14"


def mocap_split(shared: Path, work: Path) -> tuple[Path, list[Path]]:
    """A folder of symlinks to every CMU subject but the held-out one, and the held-out AMCs."""
    train = work / "cmu-train"
    train.mkdir(exist_ok=True)
    for sub in sorted((shared / "cmu").iterdir()):
        if sub.is_dir() and sub.name != HELD_OUT and not (train / sub.name).exists():
            os.symlink(sub.resolve(), train / sub.name)
    return train, sorted((shared / "cmu" / HELD_OUT).glob("*.amc"))


def one(scene: str, seed: int, mocap: Path, out: Path) -> dict:
    d = out / f"{scene}-{seed}"
    r = subprocess.run([sys.executable, "-m", "humo.cli.main", "-q", "run", str(ROOT / "scenes" / f"{scene}.yaml"),
                        "--mocap", str(mocap), "--seed", str(seed), "-o", str(d), "--no-pictures"],
                       cwd=ROOT, capture_output=True, text=True)
    summary = json.loads((d / "summary.json").read_text()) if (d / "summary.json").exists() else None
    return {"scene": scene, "seed": seed, "rc": r.returncode, "dir": str(d), "summary": summary,
            "error": r.stderr.strip().splitlines()[-1] if r.returncode and r.stderr.strip() else ""}


def _read(work: Path, scene: str, seed: int) -> dict:
    d = work / f"{scene}-{seed}"
    f = d / "summary.json"
    summary = json.loads(f.read_text()) if f.exists() else None
    ok = summary is not None and summary["check"]["hmt2"]["ok"]
    err = "" if summary is None or ok else "HMT-II fails its check"
    return {"scene": scene, "seed": seed, "rc": 0 if ok else 1, "dir": str(d), "summary": summary,
            "error": err if summary else "no summary.json"}


def jerk_cost(Q: np.ndarray, t: np.ndarray, cutoff: float = 6.0) -> float:
    """Dimensionless squared jerk of the joint angles (32 DOFs) after a 6 Hz low-pass:
    T^5 * sum_j integral(jerk_j^2) dt / sum_j A_j^2, A_j the range of DOF j over the motion
    (DOFs that hardly move weigh little instead of dividing by their tiny range)."""
    from scipy.signal import butter, filtfilt

    fs = 120.0
    tu = np.arange(t[0], t[-1], 1.0 / fs)
    if len(tu) < 20:
        return float("nan")
    X = np.stack([np.interp(tu, t, Q[:, j]) for j in range(6, Q.shape[1])], axis=1)
    b, a = butter(2, cutoff / (fs / 2))
    X = filtfilt(b, a, X, axis=0)
    J = np.gradient(np.gradient(np.gradient(X, tu, axis=0), tu, axis=0), tu, axis=0)
    T = tu[-1] - tu[0]
    A2 = ((X.max(0) - X.min(0)) ** 2).sum()
    return float(T ** 5 * (J ** 2).sum() / fs / max(A2, 1e-12))


def phase_jerk(a) -> tuple[float, float]:
    """Jerk cost (:func:`jerk_cost`) of a motion artifact's act phase and of its walk phase
    (nan without one): a walk's legs swing, a glide's do not, and the cost of n gait cycles
    grows like n^6, so the two phases are compared apart."""
    ph = np.asarray(a.arrays.get("phase", np.ones(len(a.q))))
    if len(np.unique(ph)) < 2:          # one phase: the act
        return jerk_cost(a.q, a.t), float("nan")
    act, walk = ph == 1, ph == 0
    return jerk_cost(a.q[act], a.t[act]), jerk_cost(a.q[walk], a.t[walk])


def held_out_distance(model, Q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(5,) mean over frames of the RMS joint-angle distance [rad] to the nearest held-out frame,
    per component (its own DOFs, root x, y and yaw left out)."""
    from humo.mocap.database import component_key
    from scipy.spatial import cKDTree

    out = []
    for c in model.components:
        k = component_key(model, c)
        d, _ = cKDTree(ref[:, k]).query(Q[:, k])
        out.append(float((d / np.sqrt(len(k))).mean()))
    return np.array(out)


def walk_stats(model, a, scene) -> dict | None:
    """The walk phase (phase 0) of a motion artifact ``a``: its stances (humo check's foot
    skate: a contact point's slide while on the floor), duration and root speed; None when
    the motion neither walks nor turns on the spot."""
    from humo.check.support import foot_skate, scene_groups

    ph = a.arrays.get("phase")
    if ph is None or not (np.asarray(ph) == 0).any() or len(np.unique(ph)) < 2:
        return None
    w = np.asarray(ph) == 0
    Q, t = a.q[w], a.t[w]
    travel = float(np.linalg.norm(np.diff(Q[:, :2], axis=0), axis=1).sum())
    turn = abs(float(np.diff(np.unwrap(Q[[0, -1], 3]))[0]))
    if travel < 0.5 and turn < np.deg2rad(40.0):   # neither walks nor turns on the spot
        return None
    st = foot_skate(model, Q, scene_groups(scene), scene.floor_z)
    slide = np.array([s.slide for s in st])
    v = np.linalg.norm(np.diff(Q[:, :2], axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    return {"stances": len(st), "under_2cm": int((slide < 0.02).sum()), "max_slide": float(slide.max()),
            "duration": float(t[-1] - t[0]), "root_speed_max": float(v.max())}


def walk_table(model, rows) -> None:
    """Per scene that walks or turns on the spot: HMP and HMT-II stances, the share with skate under 2 cm, the worst
    slide, the walk's duration and its largest root speed."""
    from humo import scene as scene_mod
    from humo.io import artifacts

    out = []
    for s, (_, _, done, _) in rows.items():
        sc = scene_mod.load(ROOT / "scenes" / f"{s}.yaml")
        m = sc.model(model)
        for r in done:
            pair = [walk_stats(m, artifacts.load(Path(r["dir"]) / f), sc) for f in ("hmp.npz", "hmt2.npz")]
            if pair[1] is not None:
                out.append((s, r["seed"], *pair))
    if not out:
        return
    print("\n| scene | seed | stances under 2 cm skate HMP / HMT-II | worst slide HMP / HMT-II [mm] | walk [s] | root speed max [m/s] |")
    print("|---|---|---|---|---|---|")
    for s, k, h, w in out:
        hs = f"{h['under_2cm']}/{h['stances']}" if h else "-"
        hm = f"{1000 * h['max_slide']:.0f}" if h else "-"
        print(f"| {s} | {k} | {hs} / {w['under_2cm']}/{w['stances']} | {hm} / {1000 * w['max_slide']:.1f} | "
              f"{w['duration']:.1f} | {w['root_speed_max']:.2f} |")
    print("\n| scene | runs with every stance under 2 cm, HMP / HMT-II | stances under 2 cm, HMP / HMT-II |"
          " worst slide, median over runs, HMP / HMT-II [mm] | walk [s], median |")
    print("|---|---|---|---|---|")
    for s in dict.fromkeys(r[0] for r in out):
        mine = [r for r in out if r[0] == s]
        hs = [h for _, _, h, _ in mine if h]
        ws = [w for _, _, _, w in mine]
        every = lambda xs: sum(x["under_2cm"] == x["stances"] for x in xs)  # noqa: E731
        print(f"| {s} | {every(hs)}/{len(mine)} / {every(ws)}/{len(mine)} | "
              f"{sum(x['under_2cm'] for x in hs)}/{sum(x['stances'] for x in hs)} / "
              f"{sum(x['under_2cm'] for x in ws)}/{sum(x['stances'] for x in ws)} | "
              f"{1000 * np.median([x['max_slide'] for x in hs]):.0f} / {1000 * np.median([x['max_slide'] for x in ws]):.1f} | "
              f"{np.median([x['duration'] for x in ws]):.1f} |")
    print("target: every stance's skate under 2 cm")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=SCENES)
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0 .. N-1")
    ap.add_argument("--seed", type=int, action="append", default=None,
                    help="a seed to run (repeatable; replaces --seeds)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--shared", default=str(ROOT.parent / "shared"))
    ap.add_argument("--out", default=None, help="keep the runs here (default: a temporary folder)")
    ap.add_argument("--reuse", action="store_true", help="read the runs already in --out instead of running them")
    ap.add_argument("--json", default=None, help="save the Table 2 reproduction (medians, paper, ratios) here")
    ap.add_argument("--md", default=None, help="save the Table 2 reproduction as Markdown here")
    args = ap.parse_args()
    seeds = sorted(set(args.seed)) if args.seed else list(range(args.seeds))
    shared = Path(args.shared)
    if not (shared / "cmu").exists():
        print("bench_run: ../shared/cmu not found; skipped")
        return
    from humo import model as model_mod
    from humo.io import artifacts
    from humo.mocap import read_motion, retarget

    model = model_mod.load()
    load_start = os.getloadavg()  # the machine may be shared: say how busy it was
    work = Path(args.out or tempfile.mkdtemp(prefix="humo-bench-run-"))
    work.mkdir(parents=True, exist_ok=True)
    train, held = mocap_split(shared, work)
    ref = np.concatenate([retarget(read_motion(p), model).q[::4] for p in held])
    # index the training database once, before the parallel runs share its cache
    if not args.reuse:
        subprocess.run([sys.executable, "-m", "humo.cli.main", "-q", "mocap", "index", str(train), "-o",
                        str(work / "db.npz")], cwd=ROOT, check=True)
    jobs = [(s, k) for s in args.scenes for k in seeds]
    if args.reuse:
        results = [_read(work, s, k) for s, k in jobs]
    else:
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
            results = list(ex.map(lambda j: one(j[0], j[1], work / "db.npz", work), jobs))
    print(f"\n## humo run over {len(seeds)} seeds per scene (database: ../shared/cmu without subject {HELD_OUT})")
    print(f"machine: {common.machine()}, {args.jobs} runs at a time\n")
    rows = {}
    for s in args.scenes:
        rs = [r for r in results if r["scene"] == s]
        ok = [r for r in rs if r["summary"] and r["summary"]["check"]["hmt2"]["ok"]]
        done = [r for r in rs if r["summary"]]
        q = {"HMP": [], "HMT-II": []}
        for r in done:
            for kind, f in (("HMP", "hmp.npz"), ("HMT-II", "hmt2.npz")):
                a = artifacts.load(Path(r["dir"]) / f)
                c = artifacts.load(Path(r["dir"]) / ("criteria-hmp.npz" if kind == "HMP" else "criteria-hmt2.npz"))
                j = {n: i for i, n in enumerate(model.joint_names)}
                tvj = [float(c.arrays["tv_joint"][:, j[n]].mean()) for n in ("lradius_rx", "rradius_rx", "ltibia_rx",
                                                                            "rtibia_rx")]
                q[kind].append((c.arrays["ps"].mean(0), np.array(tvj), held_out_distance(model, a.q, ref),
                                jerk_cost(a.q, a.t), *phase_jerk(a)))
        rows[s] = (rs, ok, done, q)
        print(f"- {s}: HMT-II passes humo check in {len(ok)}/{len(rs)} runs"
              + "".join(f"; seed {r['seed']}: {r['error'] or 'HMT-II check ' + ', '.join(r['summary']['check']['hmt2']['violations'])}"
                        for r in rs if r not in ok))
    print("\n| scene | " + " | ".join(f"PS A{k + 1} HMP / HMT-II" for k in range(5)) + " |")
    print("|---" * 6 + "|")
    for s, (_, _, done, q) in rows.items():
        if done:
            a, b = (np.mean([x[0] for x in q[k]], axis=0) for k in ("HMP", "HMT-II"))
            print(f"| {s} | " + " | ".join(f"{x:.3f} / {y:.3f}" for x, y in zip(a, b)) + " |")
    print("\n| scene | TV lradius_rx | TV rradius_rx | TV ltibia_rx | TV rtibia_rx | (HMP / HMT-II) |")
    print("|---|---|---|---|---|---|")
    for s, (_, _, done, q) in rows.items():
        if done:
            a, b = (np.mean([x[1] for x in q[k]], axis=0) for k in ("HMP", "HMT-II"))
            print(f"| {s} | " + " | ".join(f"{x:.2f} / {y:.2f}" for x, y in zip(a, b)) + " | |")
    print("\n| scene | " + " | ".join(f"held-out dist. A{k + 1} HMP / HMT-II [rad]" for k in range(5))
          + " | jerk cost HMP / HMT-II |")
    print("|---" * 7 + "|")
    for s, (_, _, done, q) in rows.items():
        if done:
            a, b = (np.mean([x[2] for x in q[k]], axis=0) for k in ("HMP", "HMT-II"))
            ja, jb = (np.median([x[3] for x in q[k]]) for k in ("HMP", "HMT-II"))
            print(f"| {s} | " + " | ".join(f"{x:.3f} / {y:.3f}" for x, y in zip(a, b)) + f" | {ja:.3g} / {jb:.3g} |")
    print("\n| scene | jerk cost, whole motion | act phase | walk phase | (HMP / HMT-II, median over seeds) |")
    print("|---|---|---|---|---|")
    for s, (_, _, done, q) in rows.items():
        if done:
            cells = []
            for i in (3, 4, 5):
                ja, jb = (np.nanmedian([x[i] for x in q[k]]) if np.isfinite([x[i] for x in q[k]]).any() else np.nan
                          for k in ("HMP", "HMT-II"))
                cells.append("-" if np.isnan(jb) else f"{ja:.3g} / {jb:.3g}")
            print(f"| {s} | " + " | ".join(cells) + " | |")
    walk_table(model, rows)
    t2 = table2.rows({(r["scene"], r["seed"]): r["summary"] for r in results})
    print(f"\n## Table 2: seconds per module, median over seeds {' '.join(map(str, seeds))}, beside the paper's")
    print(f"machine: {common.machine()} ({len(os.sched_getaffinity(0))} usable), {args.jobs} runs at a time, "
          f"load average {load_start[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end\n")
    print(table2.markdown(t2))
    print("\ntargets: HMT-II passes humo check in >= 95 % of runs; PS higher, TV lower, held-out distance lower,"
          " jerk cost no higher than the HMP's; sum at most a tenth of the paper's")
    (work / "bench_run.json").write_text(json.dumps([{k: v for k, v in r.items() if k != "summary"} |
                                                     {"seconds": r["summary"]["seconds"] if r["summary"] else None}
                                                     for r in results], indent=1))
    if args.md:
        Path(args.md).parent.mkdir(parents=True, exist_ok=True)
        Path(args.md).write_text(f"Table 2: seconds per module, median over seeds {' '.join(map(str, seeds))}\n"
                                 f"machine: {common.machine()}, {args.jobs} runs at a time\n\n"
                                 + table2.markdown(t2) + "\n")
    if args.json:
        about = {"what": "Table 2 (seconds per module), median over seeds", "machine": common.machine(),
                 "cores": os.cpu_count(), "cores_usable": len(os.sched_getaffinity(0)), "jobs": args.jobs,
                 "load_average_start": load_start, "load_average_end": os.getloadavg(), "seeds": seeds,
                 "mocap": f"{shared / 'cmu'} without subject {HELD_OUT}",
                 "command": " ".join([Path(sys.executable).name, *sys.argv])}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(table2.to_json(t2, **about), indent=1) + "\n")
        print(f"\nTable 2 saved to {args.json}")
    print(f"\nruns kept in {work}")


if __name__ == "__main__":
    main()
