"""Authoring aid for the benchmark scenes' start and goal configurations.

Usage:
    python scenes/tools/author.py check [SCENE ...]        # validate start/goal of scenes
    python scenes/tools/author.py solve SCENE start|goal    # IK from the recipe below, print YAML

How the numbers in scenes/*.yaml were derived: each start/goal is a named posture of
configs/human38.yaml, a root pose chosen by hand from the scene layout (where the feet stand,
which way the body faces), and joint overrides.  The overrides come from ``solve``: damped
least-squares IK on the DOFs named in the recipe moves the listed frames (hands, head) to the
listed target points (picked from the obstacle dimensions: e.g. "the can 6 cm above the
table top, 20 cm in from the rounded edge"), alternating with ``balance_ik`` (CoM back inside
the support polygon with the feet held, root and legs only), then the feet are put on the
floor.  The printed angles are rounded to 0.1 degree and pasted into the YAML; ``check``
re-reads the YAML and confirms: collision-free with the held object (and the clearance),
within joint limits, CoM margin >= 2 cm, support contacts on the floor.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from humo import kinematics as kin  # noqa: E402
from humo import model as model_mod  # noqa: E402
from humo import scene as scene_mod  # noqa: E402
from humo.collision import Checker  # noqa: E402
from humo.model.skeleton import place_on_floor  # noqa: E402
from humo.motion import ik as plan_ik  # noqa: E402
from humo.motion.balance import com_margin  # noqa: E402
from humo.motion.ik import balance_ik  # noqa: E402

# Recipes: which DOFs the IK may move, and frame -> target point [m] (world).
RECIPES = {
    ("picking", "start"): {"dofs": ["rhumerus", "rradius", "rwrist"], "targets": {"rhand": [0.70, -0.30, 0.35]}},
    ("walk_bend", "start"): {"dofs": ["rhumerus"], "targets": {}},
    ("walk_bend", "goal"): {"dofs": ["lowerback", "upperback", "thorax", "lowerneck", "rhumerus",
                                     "rradius", "rwrist"],
                            "targets": {"rhand": [1.55, -0.05, 0.72], "head": [1.05, 0.25, 0.8]}, "restarts": 256,
                            "spread": 0.35, "feet_held": True},
    ("placing", "start"): {"dofs": ["rhumerus", "rradius", "rwrist"], "targets": {"rhand": [0.45, -0.15, 0.88]}},
    ("placing", "goal"): {"dofs": ["rhumerus", "rradius", "rwrist"], "targets": {"rhand": [-0.62, 0.1, 1.47]}},
    ("more_bending", "goal"): {"dofs": ["lowerback_rx", "upperback_rx", "thorax_rx", "lowerneck_rx", "lhumerus", "lradius", "lwrist",
                                        "rhumerus", "rradius", "rwrist"],
                               "targets": {"lhand": [0.41, 0.13, 0.24], "rhand": [0.41, -0.13, 0.24]}, "restarts": 128, "seed": 1},
    ("picking", "goal"): {"dofs": ["rhumerus", "rradius", "rwrist"], "targets": {"rhand": [0.56, -0.2, 1.28]}},
}


def dof_indices(model, names):
    out = []
    for n in names:
        if n in model.dof_names:
            out.append(model.dof_names.index(n))
        else:
            b = model.body(n)
            out += [int(d) for d in model.body_dof[b] if d >= 0]
    return np.array(sorted(out))


def ik(model, Q, dofs, targets, iterations=150, damping=1e-3):
    """Batched damped least squares: move ``dofs`` of every row of Q (n, 38) so that each
    frame reaches its target point; joint limits hold (clipped each step)."""
    Q = np.array(Q, float)
    for _ in range(iterations):
        J, e = [], []
        for frame, x in targets.items():
            J.append(kin.frame_jacobian(model, Q, frame)[:, :3][:, :, dofs])
            e.append(np.asarray(x) - kin.frame_points(model, Q, frame))
        J, e = np.concatenate(J, 1), np.concatenate(e, 1)
        JJ = J @ J.transpose(0, 2, 1) + damping * np.eye(e.shape[1])
        dq = (J.transpose(0, 2, 1) @ np.linalg.solve(JJ, e[..., None]))[..., 0]
        Q[:, dofs] = np.clip(Q[:, dofs] + np.clip(dq, -0.1, 0.1), model.lower[dofs], model.upper[dofs])
    err = np.max([np.linalg.norm(np.asarray(x) - kin.frame_points(model, Q, f), axis=-1) for f, x in targets.items()], axis=0)
    return Q, err


def solve(scene, which, restarts=None, seed=None):
    """The recipe's IK from ``restarts`` random starts of its DOFs (seeded), alternating with
    balance_ik on the legs and root; keeps the reaching solution with the most clearance."""
    base = model_mod.load()
    model = scene.model(base)
    recipe = RECIPES[(scene.name, which)]
    restarts = recipe.get("restarts", 64) if restarts is None else restarts
    seed = recipe.get("seed", 0) if seed is None else seed
    q0 = (scene.start if which == "start" else scene.goal).copy()
    support = scene.start_support if which == "start" else scene.goal_support
    dofs = dof_indices(model, recipe["dofs"])
    legs = np.zeros(model.dof, bool)
    legs[model.components["A1"]] = True
    rng = np.random.default_rng(seed)
    Q = np.repeat(q0[None], restarts, 0)
    if "spread" in recipe:
        # Restarts near the named posture (normal, ``spread`` rad), legs and root included.
        near = np.r_[dofs, model.components["A1"][3:]]
        Q[1:, near] += rng.normal(0.0, recipe["spread"], (restarts - 1, len(near)))
        Q = np.clip(Q, model.lower, model.upper)
    else:
        Q[1:, dofs] = rng.uniform(model.lower[dofs], model.upper[dofs], (restarts - 1, len(dofs)))
    if recipe.get("feet_held"):
        # One IK for everything: the posture's feet held, balance kept, legs + recipe DOFs.
        movable = legs.copy()
        movable[dofs] = True
        r = plan_ik.solve(model, Q, hold=tuple(support), anchors=np.repeat(q0[None], restarts, 0),
                          support=tuple(support), margin=0.02, movable=movable, iterations=150,
                          targets=[plan_ik.FrameTarget(f, np.asarray(x, float)) for f, x in recipe["targets"].items()])
        Q, err = r.q, np.where(r.ok, r.target_error, np.inf)
    else:
        err = np.zeros(restarts)
        for _ in range(3):
            if recipe["targets"]:
                Q, err = ik(model, Q, dofs, recipe["targets"])
            Q = balance_ik(model, Q, support, movable=legs).q
            Q = np.stack([place_on_floor(model, q, support, scene.floor_z) for q in Q])
    checker = Checker(scene, model)
    free = ~checker.in_collision(Q, support=support) & (err < 0.01) & (com_margin(model, Q, support) >= 0.02)
    clr = np.where(free, checker.clearance(Q), -np.inf)
    return model, Q[int(np.argmax(clr))]


def report(scene, model, q, support, label, checker):
    lim = bool(model.within_limits(q))
    margin = float(com_margin(model, q, support))
    hit = bool(checker.in_collision(q[None], support=support)[0])
    clr = float(checker.clearance(q[None])[0])
    feet = np.concatenate([kin.contact_points(model, q, s)[:, 2] for s in support]).min() - scene.floor_z
    print(f"  {label}: collision-free {not hit}, clearance {clr * 100:.1f} cm, limits {lim}, "
          f"CoM margin {margin * 100:.1f} cm, lowest support point {feet * 1000:.1f} mm above the floor")
    for what in checker.explain(q, support=support)[:5]:
        print(f"    contact: {what[0]} - {what[1]}: {what[2] * 100:.1f} cm deep")
    return (not hit) and lim and margin >= 0.02 and abs(feet) < 1e-3


def yaml_joints(model, q, ref):
    out = {}
    for b in range(1, model.n_bodies):
        vals = {}
        for s, name in zip(range(3), ("rx", "ry", "rz")):
            d = model.body_dof[b, s]
            if d >= 0 and abs(q[d] - ref[d]) > 1e-6:
                vals[name] = round(float(np.degrees(q[d])), 1)
        if vals:
            out[model.body_names[b]] = vals
    return out


def main(argv):
    if not argv or argv[0] not in ("check", "solve"):
        print(__doc__)
        return 2
    base = model_mod.load()
    if argv[0] == "solve":
        scene = scene_mod.load(argv[1])
        model, q = solve(scene, argv[2])
        checker = Checker(scene, model)
        sup = scene.start_support if argv[2] == "start" else scene.goal_support
        report(scene, model, q, sup, argv[2], checker)
        print("root:", {k: round(float(v), 4) for k, v in zip(["x", "y", "z"], q[:3])},
              {k: round(float(np.degrees(v)), 1) for k, v in zip(["yaw", "pitch", "roll"], q[3:6])})
        print("joints:", yaml_joints(model, q, np.zeros(model.dof)))
        return 0
    paths = argv[1:] or sorted(str(p) for p in (ROOT / "scenes").glob("*.yaml"))
    ok = True
    for p in paths:
        scene = scene_mod.load(p)
        model = scene.model(base)
        checker = Checker(scene, model)
        print(f"{scene.name}: {len(scene.obstacles)} obstacles, {scene.triangle_count()} triangles")
        ok &= report(scene, model, scene.start, scene.start_support, "start", checker)
        ok &= report(scene, model, scene.goal, scene.goal_support, "goal", checker)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
