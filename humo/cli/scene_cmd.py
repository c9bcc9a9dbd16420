"""``humo scene check SCENE``: validate a scene file and report on its start and goal."""
from __future__ import annotations

import click

#: [m] What ``scene goal`` asks of the IK beyond the goal check's CoM margin
#: (humo.model.postures.COM_MARGIN): the printed block rounds joints to 0.01 deg, which moves
#: the CoM by a few tenths of a millimetre, and the block must still pass ``scene check``.
ROUNDING_MARGIN = 0.001


@click.group("scene")
def scene() -> None:
    """Scene files: validation and summaries."""


@scene.command("check")
@click.argument("scene_path", metavar="SCENE", type=click.Path(dir_okay=False))
def check(scene_path: str) -> int:
    """Validate SCENE: obstacle and triangle counts, whether start and goal are
    collision-free (naming what collides; the goal also clear by the planner's search
    margin), within joint limits and statically balanced on the floor: the checks humo plan
    stops on.  Exit 0 when all hold, 1 when one fails, 2 when the file is bad."""
    import numpy as np

    from humo import model as model_mod
    from humo.collision import Checker
    from humo.model import kinematics as kin
    from humo.scene import load

    sc = load(scene_path)
    base = model_mod.load()
    model = sc.model(base)
    click.echo(f"scene {sc.name} ({sc.path}): {len(sc.obstacles)} obstacles, {sc.triangle_count():,} triangles")
    for o in sc.obstacles:
        kind = "solid" if o.watertight else "surface (not watertight)"
        lo, hi = (np.round(x, 3).tolist() for x in o.mesh.bounds)
        click.echo(f"  {o.name:<14} {o.kind:<12} {len(o.mesh.faces):>8,} triangles  {kind:<24}  bounds {lo}..{hi} m")
    if sc.floor_from:
        click.echo(f"floor: z = {sc.floor_z:.3f} m from {sc.floor_from} ({sc.floor_dropped:,} floor triangles "
                   f"left out of collision)")
    for h in sc.held:
        click.echo(f"  held: {h.name} in {h.body}, {h.mass:g} kg, {len(h.capsules)} capsule(s)")
    checker = Checker(sc, model)
    f = checker.field
    click.echo(f"collision scene: built in {checker.build_seconds:.2f} s (distance field {'x'.join(map(str, f.shape))}, "
               f"h = {f.h * 1000:.1f} mm, {'from cache' if f.cached else 'computed'})")
    ok = True
    goal = sc.goal
    if sc.goal_targets:  # the goal plan will use
        from humo.scene.goal import RESTARTS

        from humo.plan.planner import task_goal

        g = task_goal(sc, model, checker)
        goal = g.q
        how = "from the goal posture" if g.restart == 0 else f"from IK start {g.restart + 1} of {RESTARTS}"
        click.echo(f"goal: solved from its targets {how} (the goal humo plan uses)" if g.ok else f"goal: {g.message}")
        ok &= g.ok
    from humo.plan.planner import endpoint_checks

    for r, q in zip(endpoint_checks(sc, model, checker, sc.start, goal), (sc.start, goal)):
        ok &= _report(r, q, checker)
    for t in sc.goal_targets:
        x = kin.frame_points(model, goal, t.frame)
        click.echo(f"goal target {t.frame}: {np.round(t.position, 3).tolist()} (the goal reaches it within "
                   f"{np.linalg.norm(x - t.position) * 100:.1f} cm)")
    click.echo("ok" if ok else "FAILED")
    return 0 if ok else 1


@scene.command("goal")
@click.argument("scene_path", metavar="SCENE", type=click.Path(dir_okay=False))
@click.option("--target", "targets", multiple=True, metavar="FRAME=X,Y,Z",
              help="A goal target [m], instead of the scene's (repeatable), e.g. rhand=0.5,-0.2,1.1.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed of the IK restarts (default: the scene's).")
def goal_cmd(scene_path: str, targets: tuple[str, ...], seed: int | None) -> int:
    """Solve SCENE's goal from its targets (or --target FRAME=X,Y,Z) as humo plan does:
    collision-aware IK, feet held, clear by the planner's margin, balanced with the planner's
    CoM margin (plus 1 mm for the rounding); print it as the YAML 'goal:' block to paste into
    the scene, checked as scene check and plan check it.  Exit 0 when solved, 1 when no IK
    start gives a goal that passes."""
    import dataclasses
    from pathlib import Path

    import numpy as np
    import yaml

    from humo import model as model_mod
    from humo.collision import Checker
    from humo.errors import ConfigError
    from humo.io.config import Node
    from humo.model import postures
    from humo.plan.planner import PlannerConfig, endpoint_checks, task_goal
    from humo.scene import load
    from humo.scene.goal import joints_yaml
    from humo.scene.schema import FRAMES, Target

    sc = load(scene_path)
    if targets:
        parsed = []
        for t in targets:
            frame, _, xyz = t.partition("=")
            try:
                pos = np.array([float(v) for v in xyz.split(",")])
            except ValueError:
                pos = np.zeros(0)
            if frame not in FRAMES or pos.shape != (3,) or not np.isfinite(pos).all():
                raise ConfigError(f"--target {t}: expected FRAME=X,Y,Z with FRAME one of {', '.join(FRAMES)} "
                                  f"and three finite numbers [m]")
            parsed.append(Target(frame=frame, position=pos))
        sc = dataclasses.replace(sc, goal_targets=tuple(parsed))
    if not sc.goal_targets:
        raise ConfigError(f"{scene_path}: goal: no targets to solve for; give goal.targets or --target")
    model = sc.model(model_mod.load())
    checker = Checker(sc, model)
    g = task_goal(sc, model, checker, com_margin=PlannerConfig().margin + ROUNDING_MARGIN, seed=seed)
    if not g.ok:
        click.echo(f"error: {g.message}", err=True)
        return 1
    q = g.q
    block = {"goal": {"posture": "stand", "support": list(sc.goal_support),
                      "root": {"x": round(float(q[0]), 4), "y": round(float(q[1]), 4), "z": round(float(q[2]), 4),
                               "yaw": round(float(np.degrees(q[3])), 2), "pitch": round(float(np.degrees(q[4])), 2),
                               "roll": round(float(np.degrees(q[5])), 2)},
                      "joints": joints_yaml(model, q, model.posture("stand"))}}
    # The block as the scene will read it back (the shared reader), through the goal check.
    try:
        back, _ = postures.read(Node(block["goal"], Path(scene_path), "goal"), model, floor_z=sc.floor_z)
        problem = endpoint_checks(sc, model, checker, sc.start, back.q)[1].problem()
    except ConfigError as exc:
        problem = str(exc)
    if problem:
        click.echo(f"error: the solved goal, rounded for the YAML, fails the goal check: {problem}", err=True)
        return 1
    click.echo(f"# solved by humo scene goal (IK start {g.restart + 1}, target error {g.target_error * 1000:.1f} mm, "
               f"CoM margin {g.com_margin * 1000:.0f} mm)")
    click.echo(yaml.safe_dump(block, sort_keys=False, default_flow_style=None, width=100).rstrip())
    return 0


def _report(r, q, checker) -> bool:
    """Print the lines of one endpoint check ``r`` (humo.model.postures.EndpointCheck) of
    q (38,); True when it passes."""
    label = r.label
    if r.collides:
        what = ", ".join(f"{a} - {b} ({d * 100:.1f} cm deep)" for a, b, d in r.hits[:6]) or "contact at the resolution"
        click.echo(f"{label}: IN COLLISION: {what}")
    else:
        clr = float(checker.clearance(q[None])[0])
        if r.too_close:
            what = ", ".join(f"{a} - {b}" for a, b, _ in r.close[:6]) or "contact at the margin"
            click.echo(f"{label}: collision-free (clearance {clr * 100:.1f} cm) but WITHIN the planner's "
                       f"{r.clearance * 1000:.0f} mm margin, where no search reaches it: {what}")
        else:
            click.echo(f"{label}: collision-free (clearance {clr * 100:.1f} cm)")
    if r.within_limits:
        click.echo(f"{label}: within joint limits")
    else:
        click.echo(f"{label}: OUTSIDE joint limits at {', '.join(r.outside)}")
    click.echo(f"{label}: {'statically balanced' if r.balanced else 'NOT statically balanced'} (CoM margin "
               f"{r.com_margin * 100:.1f} cm, need {r.need * 100:.0f}; support {', '.join(r.support)}, lowest support "
               f"point {r.floor_gap * 1000:.1f} mm from the floor)")
    return r.ok


COMMANDS = [scene]
