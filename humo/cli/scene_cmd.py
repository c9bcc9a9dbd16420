"""``humo scene check SCENE``: validate a scene file and report on its start and goal."""
from __future__ import annotations

import click

MIN_MARGIN = 0.02  # [m] CoM margin asked of start and goal (GUIDE: statically balanced)


@click.group("scene")
def scene() -> None:
    """Scene files: validation and summaries."""


@scene.command("check")
@click.argument("scene_path", metavar="SCENE", type=click.Path(dir_okay=False))
def check(scene_path: str) -> int:
    """Validate SCENE: obstacle and triangle counts, whether start and goal are
    collision-free (naming what collides), within joint limits and statically balanced.
    Exit 0 when all hold, 1 when one fails, 2 when the file is bad."""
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
    for label, q, support in (("start", sc.start, sc.start_support), ("goal", sc.goal, sc.goal_support)):
        ok &= _report(label, q, support, model, checker, sc.floor_z)
    if sc.goal_targets:
        for t in sc.goal_targets:
            x = kin.frame_points(model, sc.goal, t.frame)
            click.echo(f"goal target {t.frame}: {np.round(t.position, 3).tolist()} (goal posture reaches it within "
                       f"{np.linalg.norm(x - t.position) * 100:.1f} cm)")
    click.echo("ok" if ok else "FAILED")
    return 0 if ok else 1


def _report(label, q, support, model, checker, floor_z) -> bool:
    from humo.model import kinematics as kin
    from humo.motion.balance import com_margin

    hits = [c for c in checker.explain(q, support=support)]
    free = not bool(checker.in_collision(q[None], support=support)[0])
    if free:
        clr = float(checker.clearance(q[None])[0])
        click.echo(f"{label}: collision-free (clearance {clr * 100:.1f} cm)")
    else:
        what = ", ".join(f"{a} - {b} ({d * 100:.1f} cm deep)" for a, b, d in hits[:6]) or "contact at the resolution"
        click.echo(f"{label}: IN COLLISION: {what}")
    lim = bool(model.within_limits(q))
    if lim:
        click.echo(f"{label}: within joint limits")
    else:
        bad = [n for n, v, lo, hi in zip(model.dof_names, q, model.lower, model.upper) if not lo - 1e-9 <= v <= hi + 1e-9]
        click.echo(f"{label}: OUTSIDE joint limits at {', '.join(bad)}")
    margin = float(com_margin(model, q, support))
    low = min(float(kin.contact_points(model, q, s)[:, 2].min()) for s in support) - floor_z
    bal = margin >= MIN_MARGIN and abs(low) <= 1e-3
    click.echo(f"{label}: {'statically balanced' if bal else 'NOT statically balanced'} (CoM margin {margin * 100:.1f} cm, "
               f"need {MIN_MARGIN * 100:.0f}; support {', '.join(support)}, lowest support point {low * 1000:.1f} mm from the floor)")
    return free and lim and bal


COMMANDS = [scene]
