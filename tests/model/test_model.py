import numpy as np
import pytest

from humo import kinematics as kin
from humo import model as model_mod
from humo.errors import ConfigError
from humo.motion.balance import com_margin, support_points


def test_dimensions_and_components(model):
    assert model.dof == 38 and len(model.dof_names) == 38 and len(model.joint_names) == 32
    assert list(model.components) == ["A1", "A2", "A3", "A4", "A5"]
    sizes = {c: len(i) for c, i in model.components.items()}
    assert sizes == {"A1": 18, "A2": 7, "A3": 3, "A4": 5, "A5": 5}
    allidx = np.sort(np.concatenate(list(model.components.values())))
    assert np.array_equal(allidx, np.arange(38))  # a partition of the DOFs
    assert model.parent_component == {"A1": None, "A2": "A1", "A3": "A2", "A4": "A2", "A5": "A2"}
    assert set(model.components["A1"]) >= set(range(6))  # the root belongs to the lower body


def test_joint_names_are_cmu_bones(model):
    cmu_bones = {"lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "upperback",
                 "thorax", "lowerneck", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist"}
    for name in model.joint_names:
        bone, axis = name.rsplit("_", 1)
        assert bone in cmu_bones and axis in ("rx", "ry", "rz")
    # CMU subject 02's limits survive the conversion to radians
    i = model.dof_index("lfemur_rx")
    assert np.degrees([model.lower[i], model.upper[i]]) == pytest.approx([-160, 20])


def test_de_leva_masses(model):
    assert model.body_mass.sum() == pytest.approx(75.0)
    thigh = model.body_mass[model.body("lfemur")]
    assert thigh == pytest.approx(0.1416 * 75.0)
    trunk = model.body_mass[[model.body(b) for b in ("root", "lowerback", "upperback", "thorax")]].sum()
    assert trunk == pytest.approx(0.4346 * 75.0)
    for I in model.body_inertia:  # symmetric positive definite
        assert np.allclose(I, I.T) and np.all(np.linalg.eigvalsh(I) > 0)


def test_stature_and_scaling(model):
    q = model.posture("stand")
    head_top = kin.capsules(model, q)[1][model.capsule_names.index("head"), 2] + model.capsule_radius[model.capsule_names.index("head")]
    assert head_top == pytest.approx(1.75, abs=0.01)
    small = model_mod.load(height=1.5, mass=60.0)
    assert small.body_mass.sum() == pytest.approx(60.0)
    assert np.allclose(small.body_bone, model.body_bone * 1.5 / 1.75)
    assert np.allclose(small.capsule_radius, model.capsule_radius * 1.5 / 1.75)
    k = (60.0 / 75.0) * (1.5 / 1.75) ** 2
    assert np.allclose(small.body_inertia, model.body_inertia * k)
    qs = small.posture("stand")
    assert kin.com(small, qs)[2] == pytest.approx(kin.com(model, q)[2] * 1.5 / 1.75, rel=1e-6)


@pytest.mark.parametrize("name", ["stand", "crouch", "kneel", "bend", "t-pose"])
def test_postures_are_valid(model, name):
    q = model.posture(name)
    assert model.within_limits(q)
    sup = model.posture_support[name]
    # the support contacts rest on the floor and the posture is statically balanced
    z = support_points(model, q, sup)[:, 2]
    assert z.min() == pytest.approx(0.0, abs=1e-9)
    assert com_margin(model, q, sup) > 0.02
    if sup == ("lfoot", "rfoot"):
        assert np.abs(z).max() < 2e-3  # feet flat


def test_unknown_posture_lists_choices(model):
    with pytest.raises(ConfigError, match="available postures: t-pose, stand"):
        model.posture("sit")


def test_bad_yaml_names_file_and_key(tmp_path):
    src = model_mod.default_model_path().read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(src.replace("  - name: ltibia\n", "  - name: ltibia\n    lenght: 0.4\n"))
    with pytest.raises(ConfigError) as e:
        model_mod.load(bad)
    msg = str(e.value)
    assert str(bad) in msg and "bodies[2]" in msg and "did you mean 'length'" in msg
    bad.write_text(src.replace("length: 0.42829", "length: .nan", 1))
    with pytest.raises(ConfigError, match="finite"):
        model_mod.load(bad)
    with pytest.raises(ConfigError, match="no such file"):
        model_mod.load(tmp_path / "missing.yaml")


def test_attach_held_object(model):
    from humo import dynamics as dyn
    from humo.model.skeleton import attach

    q = model.posture("t-pose")
    held = attach(model, "rwrist", mass=2.0, com=np.array([0.0, -0.2, 0.0]),
                  capsules=[("box", np.array([0.0, -0.15, 0.0]), np.array([0.0, -0.25, 0.0]), 0.04)])
    assert held.mass == pytest.approx(77.0) and len(held.capsule_names) == len(model.capsule_names) + 1
    assert held.capsule_names[-1] == "held:box"
    # the whole-body CoM moves exactly as a 2 kg point at the object's CoM would move it
    T = kin.fk(model, q)
    b = model.body("rwrist")
    obj = T[b, :3, :3] @ np.array([0.0, -0.2, 0.0]) + T[b, :3, 3]
    want = (75.0 * kin.com(model, q) + 2.0 * obj) / 77.0
    np.testing.assert_allclose(kin.com(held, q), want, atol=1e-12)
    # and Pinocchio, built from the held model, agrees on torques
    z = np.zeros((1, 38))
    a = dyn.inverse_dynamics(held, q[None], z, z)
    p = dyn.inverse_dynamics(held, q[None], z, z, backend="pinocchio")
    np.testing.assert_allclose(a.tau, p.tau, atol=1e-8)
    assert np.abs(a.tau).max() > np.abs(dyn.inverse_dynamics(model, q[None], z, z).tau).max()
