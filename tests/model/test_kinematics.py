import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import random_configurations
from humo import dynamics as dyn
from humo import kinematics as kin
from humo.model import rotations as rot


def test_fk_matches_pinocchio(model, rng):
    Q = random_configurations(model, rng, 200)
    pm, _ = dyn.build_pinocchio(model)
    data = pm.createData()
    qp = dyn.to_pinocchio(model, Q)
    T = kin.fk(model, Q)
    C = kin.com(model, Q)
    for t in range(len(Q)):
        pin.forwardKinematics(pm, data, qp[t])
        pin.updateFramePlacements(pm, data)
        for b, name in enumerate(model.body_names):
            M = data.oMf[pm.getFrameId(name)]
            np.testing.assert_allclose(T[t, b, :3, :3], M.rotation, atol=1e-9)
            np.testing.assert_allclose(T[t, b, :3, 3], M.translation, atol=1e-9)
        np.testing.assert_allclose(C[t], pin.centerOfMass(pm, data, qp[t]), atol=1e-9)


def test_batch_axes_are_kept(model, rng):
    Q = random_configurations(model, rng, 12).reshape(3, 4, 38)
    T = kin.fk(model, Q)
    assert T.shape == (3, 4, model.n_bodies, 4, 4)
    p0, p1, r = kin.capsules(model, Q)
    assert p0.shape == (3, 4, len(model.capsule_names), 3) and r.shape == (len(model.capsule_names),)
    assert kin.com(model, Q).shape == (3, 4, 3)
    np.testing.assert_allclose(kin.fk(model, Q[1, 2]), T[1, 2], atol=1e-15)
    assert kin.com_jacobian(model, Q).shape == (3, 4, 3, 38)


def test_capsules_follow_their_bodies(model, rng):
    Q = random_configurations(model, rng, 20)
    T = kin.fk(model, Q)
    p0, p1, _ = kin.capsules(model, Q)
    for c, b in enumerate(model.capsule_body):
        want = np.einsum("nij,j->ni", T[:, b, :3, :3], model.capsule_a[c]) + T[:, b, :3, 3]
        np.testing.assert_allclose(p0[:, c], want, atol=1e-12)
    # rigid: capsule lengths never change
    np.testing.assert_allclose(np.linalg.norm(p1 - p0, axis=-1),
                               np.broadcast_to(np.linalg.norm(model.capsule_b - model.capsule_a, axis=-1), p0.shape[:2]), atol=1e-12)


def _fd(f, Q, eps=1e-6):
    cols = []
    for j in range(Q.shape[-1]):
        dq = np.zeros(Q.shape[-1])
        dq[j] = eps
        cols.append((f(Q + dq) - f(Q - dq)) / (2 * eps))
    return np.stack(cols, axis=-1)


def test_com_jacobian_matches_finite_differences(model, rng):
    Q = random_configurations(model, rng, 8)
    J = kin.com_jacobian(model, Q)
    np.testing.assert_allclose(J, _fd(lambda x: kin.com(model, x), Q), atol=1e-7)


@pytest.mark.parametrize("frame", ["lhand", "rhand", "lfoot", "rfoot", "head"])
def test_frame_jacobians_match_finite_differences(model, rng, frame):
    Q = random_configurations(model, rng, 6)
    J = kin.frame_jacobian(model, Q, frame)
    np.testing.assert_allclose(J[:, :3], _fd(lambda x: kin.frame_points(model, x, frame), Q), atol=1e-7)
    # angular part: R(q + e dq) ~ exp(skew(J_w dq) e) R(q)
    eps = 1e-6
    R0 = kin.frame_rotation(model, Q, frame)
    for j in range(38):
        dq = np.zeros(38)
        dq[j] = eps
        dR = (kin.frame_rotation(model, Q + dq, frame) - kin.frame_rotation(model, Q - dq, frame)) / (2 * eps)
        W = dR @ np.swapaxes(R0, -1, -2)  # skew(omega)
        omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
        np.testing.assert_allclose(J[:, 3:, j], omega, atol=1e-7)


angles = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(angles, st.floats(-1.5, 1.5), angles)
def test_euler_roundtrip(z, y, x):
    R = rot.euler_zyx_to_matrix(np.array([z, y, x]))
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(rot.euler_zyx_to_matrix(rot.matrix_to_euler_zyx(R)), R, atol=1e-9)
    np.testing.assert_allclose(R, rot.rot_z(z) @ rot.rot_y(y) @ rot.rot_x(x), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1))
def test_quaternion_roundtrip(v):
    q = np.array(v) / np.linalg.norm(v)
    back = rot.matrix_to_quat(rot.quat_to_matrix(q))
    assert min(np.abs(back - q).max(), np.abs(back + q).max()) < 1e-9  # q and -q are one rotation
    assert back[0] >= 0
