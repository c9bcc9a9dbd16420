import numpy as np
import pytest

from humo import kinematics as kin
from humo.motion import ik
from humo.motion.balance import com_margin, hull_of, polygon_margin, support_points
from humo.motion.ik import balance_ik

FEET = ("lfoot", "rfoot")


def _unbalanced(model):
    """Stand holding 12 kg at the right hand, reaching forward with the trunk bent: the CoM
    leaves the support polygon."""
    from humo.model.skeleton import attach

    held = attach(model, "rwrist", mass=12.0, com=model.frames["rhand"][1])
    q = model.posture("stand")
    for name, deg in [("lowerback_rx", 45), ("upperback_rx", 20), ("rhumerus_rx", 60),
                      ("rhumerus_ry", 15.7), ("rhumerus_rz", -90), ("rradius_rx", 38.7)]:
        q[model.dof_index(name)] = np.radians(deg)
    return held, q


def test_balance_projection_moves_com_inside_and_holds_feet(model):
    model, q = _unbalanced(model)
    assert com_margin(model, q, FEET) < 0  # really out of balance
    movable = np.zeros(38, bool)
    movable[model.components["A1"]] = True  # only the lower body and root may move
    r = balance_ik(model, q[None], FEET, margin=0.02, movable=movable)
    assert r.ok[0]
    assert com_margin(model, r.q, FEET)[0] >= 0.02 - 1e-9
    before = support_points(model, q, FEET)
    after = support_points(model, r.q[0], FEET)
    assert np.linalg.norm(after - before, axis=-1).max() <= 1e-3  # every sole point within 1 mm
    np.testing.assert_array_equal(r.q[0][~movable], q[~movable])
    assert model.within_limits(r.q[0])


def test_projection_is_local(model):
    """A configuration that already has its margin is not moved."""
    q = model.posture("crouch")
    r = balance_ik(model, q[None], FEET, margin=0.02)
    np.testing.assert_array_equal(r.q[0], q)


def test_batch_of_random_perturbations(model, rng):
    base = model.posture("stand")
    Q = base + rng.normal(0, 0.25, size=(40, 38)) * (np.arange(38) >= 18)  # upper body only
    Q = model.clip(Q)
    movable = np.zeros(38, bool)
    movable[:18] = True
    r = balance_ik(model, Q, FEET, margin=0.015, movable=movable, anchors=np.broadcast_to(base, Q.shape))
    assert r.ok.mean() > 0.9
    m = com_margin(model, r.q[r.ok], FEET)
    assert m.min() >= 0.015 - 1e-9 and r.foot_error[r.ok].max() <= 1e-3


def test_target_ik_reaches_and_keeps_balance(model):
    q = model.posture("stand")
    hand = kin.frame_points(model, q, "rhand")
    goal = hand + np.array([0.25, -0.05, 0.30])
    r = ik.solve(model, q[None], hold=FEET, support=FEET, margin=0.02,
                 targets=[ik.FrameTarget("rhand", goal)], iterations=60)
    assert r.ok[0] and r.target_error[0] < 5e-3 and r.contact_error[0] < 1e-3
    assert np.linalg.norm(kin.frame_points(model, r.q[0], "rhand") - goal) < 5e-3


def test_hull_margin_matches_batched(model, rng):
    pts = support_points(model, model.posture("stand"), FEET)[:, :2]
    hull = hull_of(pts)
    x = rng.uniform(-0.3, 0.3, size=(200, 2))
    a = (x @ hull.normals.T - hull.offsets).min(-1)
    b = polygon_margin(np.broadcast_to(pts, (200,) + pts.shape), x)
    np.testing.assert_allclose(a, b, atol=1e-12)
    # a point inside a rectangle: the margin is its distance to the nearest side
    sq = np.array([[0, 0], [1, 0], [1, 2], [0, 2.0]])
    assert polygon_margin(sq[None], np.array([[0.3, 1.5]]))[0] == pytest.approx(0.3)
    assert polygon_margin(sq[None], np.array([[1.3, 1.5]]))[0] == pytest.approx(-0.3)


def test_damped_step_row_space_form_equals_joint_space_form(rng):
    """With fewer task rows than DOFs the step comes from the m x m system; it is the same
    damped least-squares step as the d x d one (before the trust region)."""
    from humo.motion.ik import _damped_step

    J, e = rng.normal(size=(5, 8, 20)), rng.normal(size=(5, 8))
    JT = J.transpose(0, 2, 1)
    primal = np.linalg.solve(JT @ J + 1e-3 * np.eye(20), JT @ e[..., None])[..., 0]
    np.testing.assert_allclose(_damped_step(J, e, 1e-3, np.inf), primal, rtol=1e-8, atol=1e-10)
    short = _damped_step(J, e, 1e-3, 0.2)
    assert np.all(np.linalg.norm(short, axis=-1) <= 0.2 + 1e-12)


def test_jacobian_columns_of_some_dofs_equal_the_full_ones(model, rng):
    """The IK asks the kinematics for its movable DOFs' columns only: they must be the same
    columns as in the full 38-DOF Jacobians (points, rotation, CoM)."""
    from humo.model import kinematics as kin

    Q = model.clip(model.posture("stand") + rng.normal(0, 0.3, size=(4, 38)))
    pose = kin.pose_soa(model, Q)
    full = kin.dof_axes_soa(model, Q, pose)
    for dofs in (np.arange(38), np.array([0, 2, 4, 7, 20, 37]), model.components["A5"]):
        axes = kin.Axes(full.w[dofs], full.p[dofs])
        b = model.body_names.index("rwrist")
        x = kin.points_soa(pose, np.array([b]), np.array([[0.05, 0.0, 0.02]]))[0]
        np.testing.assert_allclose(kin.point_jacobian_soa(model, axes, b, x, dofs),
                                   kin.point_jacobian_soa(model, full, b, x)[dofs], atol=1e-12)
        np.testing.assert_allclose(kin.rotation_jacobian_soa(model, axes, b, dofs),
                                   kin.rotation_jacobian_soa(model, full, b)[dofs], atol=1e-12)
        np.testing.assert_allclose(kin.com_jacobian_soa(model, Q, pose, axes, dofs),
                                   kin.com_jacobian_soa(model, Q, pose, full)[dofs], atol=1e-12)
