"""The planner's ZMP pass (``humo.plan.timing.balance_frames``) against the rule it replaced,
on the same timed frames: per scene, rounds, duration, violations left, jerk cost of the
result and the pass's CPU seconds (medians over seeds).

    python benchmarks/bench_zmp.py [--seeds 5] [scene ...]

The frames are the HMP's act phase as ``humo plan`` times it (default profile, 30 fps), taken
just before the pass.  The old rule, kept here as the reference: every violating frame first
perturbed by IK with its ZMP - CoM offset, then the time steps around every violating frame
stretched by 1.3 per round (12 rounds at most).  The new one stretches each frame by what its
ZMP needs (a closed form) and perturbs only the frames no stretch can fix.
"""
from __future__ import annotations

import common  # noqa: F401  (one thread per process)
import argparse
import time

import numpy as np

from bench_run import jerk_cost

SCENES = ["reach_shelf", "picking", "placing", "more_bending"]


def old_rule(ctx, Q, t, cfg, slowdown: float = 1.3):
    """The pass before the closed form: perturb first, then stretch by ``slowdown``."""
    from humo.plan import timing as T

    Q, _ = T.smooth_frames(ctx, Q, cfg.smooth_sigma * cfg.fps)
    dt = np.diff(t)
    rounds = 0
    for rounds in range(1, cfg.rounds + 1):
        t = np.concatenate([[0.0], np.cumsum(dt)])
        margin, offset = T.zmp_margins(ctx, Q, t)
        bad = np.flatnonzero(margin < cfg.zmp_margin)
        if len(bad) == 0:
            break
        Q, _ = T.perturb_frames(ctx, Q, bad, offset, cfg)  # every violating frame, first
        k = np.arange(len(dt))[:, None]
        dt = dt * slowdown ** np.exp(-0.5 * ((k - bad[None, :] + 0.5) / 3.0) ** 2).max(axis=1)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    margin, _ = T.zmp_margins(ctx, Q, t)
    return Q, t, rounds, int((margin < cfg.zmp_margin).sum())


def new_rule(ctx, Q, t, cfg):
    from humo.plan import timing as T

    Q, t, rep = T.balance_frames(ctx, Q, t, cfg)
    return Q, t, rep.rounds, rep.violations


def timed_frames(name: str, seeds) -> list:
    """[(ctx, Q, t, cfg, seed)]: the frames the planner hands its ZMP pass, per seed."""
    from humo import model as model_mod
    from humo import scene as scene_mod
    from humo.collision import Checker
    from humo.plan import planner as P
    from humo.plan import timing as T

    base = model_mod.load()
    sc = scene_mod.load(common.scene_path(name))
    checker = Checker(sc, sc.model(base))
    got = []
    real = T.balance_frames

    def grab(ctx, Q, t, cfg):
        got.append((ctx, Q.copy(), t.copy(), cfg))
        return real(ctx, Q, t, cfg)

    out = []
    T.balance_frames = grab
    try:
        for s in seeds:
            got.clear()
            P.plan(sc, base, seed=s, checker=checker, time_limit=300)  # a loaded machine: no wall-clock misses
            out.append(got[-1] + (s,))
    finally:
        T.balance_frames = real
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*", default=SCENES)
    ap.add_argument("--seeds", type=int, default=5)
    a = ap.parse_args()
    print(f"\n## the ZMP pass: closed-form stretch (now) against perturb-then-1.3x (before), {a.seeds} seeds")
    print(f"machine: {common.machine()}\n")
    head = ("scene", "rule", "rounds", "duration [s]", "violations left", "jerk cost", "pass CPU [s]")
    print(" | ".join(head))
    print("|".join("---" for _ in head))
    for name in a.scenes:
        cases = timed_frames(name, range(a.seeds))
        for label, rule in (("before", old_rule), ("now", new_rule)):
            rows = []
            for ctx, Q, t, cfg, _ in cases:
                c0 = time.process_time()
                Qo, to, rounds, viol = rule(ctx, Q, t, cfg)
                rows.append((rounds, to[-1], viol, jerk_cost(Qo, to), time.process_time() - c0))
            med = np.median(np.array(rows), axis=0)
            print(f"{name} | {label} | {med[0]:.0f} | {med[1]:.2f} | {sum(r[2] for r in rows)} | {med[3]:.3g} | {med[4]:.3f}")
    print("\nmedians over the seeds (violations: the sum); the jerk cost as in bench_run.py (lower is smoother)")


if __name__ == "__main__":
    main()
