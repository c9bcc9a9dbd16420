import numpy as np
import pinocchio as pin
import pytest

from helpers import random_configurations
from humo import dynamics as dyn
from humo import kinematics as kin


def test_configuration_roundtrip(model, rng):
    Q = random_configurations(model, rng, 50)
    np.testing.assert_allclose(dyn.from_pinocchio(model, dyn.to_pinocchio(model, Q)), Q, atol=1e-12)


def test_velocity_conversion_agrees_with_pinocchio_integration(model, rng):
    """q_pin(t + h) must equal pin.integrate(q_pin(t), v h) to second order."""
    pm, _ = dyn.build_pinocchio(model)
    Q = random_configurations(model, rng, 10)
    Qd = rng.normal(size=Q.shape)
    h = 1e-6
    qp, v = dyn.to_pinocchio(model, Q, Qd)
    qp_next = dyn.to_pinocchio(model, Q + h * Qd)
    for t in range(len(Q)):
        v_fd = pin.difference(pm, qp[t], qp_next[t]) / h
        np.testing.assert_allclose(v[t], v_fd, atol=1e-5)


def test_acceleration_conversion_agrees_with_differentiated_velocity(model, rng):
    Q = random_configurations(model, rng, 10)
    Qd = rng.normal(size=Q.shape)
    Qdd = rng.normal(size=Q.shape)
    h = 1e-6
    _, v0, a = dyn.to_pinocchio(model, Q, Qd, Qdd)
    _, v1 = dyn.to_pinocchio(model, Q + h * Qd, Qd + h * Qdd)
    np.testing.assert_allclose(a, (v1 - v0) / h, atol=1e-4)


def test_numpy_rnea_matches_pinocchio(model, rng):
    Q = random_configurations(model, rng, 40)
    Qd = rng.normal(size=Q.shape)
    Qdd = rng.normal(size=Q.shape)
    a = dyn.inverse_dynamics(model, Q, Qd, Qdd)
    b = dyn.inverse_dynamics(model, Q, Qd, Qdd, backend="pinocchio")
    assert np.abs(a.tau).max() > 10.0  # the test is not trivially zero
    np.testing.assert_allclose(a.tau, b.tau, atol=1e-8)
    np.testing.assert_allclose(a.base_force, b.base_force, atol=1e-8)
    np.testing.assert_allclose(a.base_moment, b.base_moment, atol=1e-8)
    np.testing.assert_allclose(a.zmp, b.zmp, atol=1e-8)


@pytest.mark.parametrize("posture", ["stand", "crouch", "kneel", "bend"])
def test_static_zmp_is_com_projection(model, posture):
    q = model.posture(posture)[None]
    z = np.zeros_like(q)
    r = dyn.inverse_dynamics(model, q, z, z)
    np.testing.assert_allclose(r.zmp, kin.com(model, q)[:, :2], atol=1e-12)
    np.testing.assert_allclose(r.base_force, [[0, 0, 75.0 * 9.81]], atol=1e-9)


def test_zmp_shifts_against_acceleration(model):
    """Accelerating the whole body forward moves the ZMP backward by h * a / g."""
    q = model.posture("stand")[None]
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    qdd[0, 0] = 1.0  # 1 m/s^2 forward
    r = dyn.inverse_dynamics(model, q, qd, qdd)
    c = kin.com(model, q)[0]
    assert r.zmp[0, 0] == pytest.approx(c[0] - c[2] * 1.0 / 9.81, abs=1e-9)


def test_gravity_torque_of_a_raised_arm(model):
    """Holding the left arm horizontal (t-pose) needs a shoulder torque of m g d about the
    forward axis; arms down (stand) need almost none."""
    z = np.zeros((1, 38))
    tp = dyn.inverse_dynamics(model, model.posture("t-pose")[None], z, z)
    st = dyn.inverse_dynamics(model, model.posture("stand")[None], z, z)
    arm = [model.body(b) for b in ("lhumerus", "lradius", "lwrist")]
    T = kin.fk(model, model.posture("t-pose"))
    com_arm = sum(model.body_mass[b] * (T[b, :3, :3] @ model.body_com[b] + T[b, :3, 3]) for b in arm) / model.body_mass[arm].sum()
    lever = com_arm[1] - T[model.body("lhumerus"), 1, 3]
    expected = model.body_mass[arm].sum() * 9.81 * lever
    idx = [model.joint_names.index(f"lhumerus_{a}") for a in ("rx", "ry", "rz")]
    from humo.model.kinematics import dof_axes_soa
    axes = [dof_axes_soa(model, model.posture("t-pose")[None]).w[6 + i][:, 0] for i in idx]
    moment = np.linalg.lstsq(np.stack(axes), tp.tau[0, idx], rcond=None)[0]
    assert moment[0] == pytest.approx(-expected, rel=1e-6) or moment[0] == pytest.approx(expected, rel=1e-6)
    assert np.abs(st.tau[0, idx]).max() < 0.2 * abs(expected)
