"""The shared posture reader (humo.model.postures.read) on the posture / support / root /
joints forms and on bad input, and the start/goal check (postures.check) on each of its
failures.  The scene-level agreement of ``scene check`` and ``plan`` is in
tests/scene/test_endpoint_checks.py."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from humo import kinematics as kin
from humo import model as model_mod
from humo.errors import ConfigError
from humo.io.config import Node
from humo.model import postures
from humo.motion.balance import com_margin

FILE = Path("where.yaml")


def _read(value, model, key="goal", **kw):
    return postures.read(Node(value, FILE, key), model, **kw)


def _lowest(model, q, support):
    return min(float(kin.contact_points(model, q, s)[:, 2].min()) for s in support)


# -- the forms -------------------------------------------------------------------------------
def test_a_named_posture_and_its_support(model):
    p, rest = _read({"posture": "crouch"}, model)
    assert np.array_equal(p.q, model.posture("crouch")) and p.support == model.posture_support["crouch"]
    assert p.name == "crouch" and rest == {} and not p.q.flags.writeable
    default, _ = _read({}, model)  # a scene's start or goal without a posture stands
    assert default.name == "stand" and np.array_equal(default.q, model.posture("stand"))


def test_root_values_and_the_floor(model):
    p, _ = _read({"posture": "stand", "root": {"x": 0.3, "y": -0.2, "yaw": 30}}, model, floor_z=0.25)
    assert p.q[0] == 0.3 and p.q[1] == -0.2 and p.q[3] == pytest.approx(np.radians(30))
    assert _lowest(model, p.q, p.support) == pytest.approx(0.25, abs=1e-12)  # no z: on the floor
    auto, _ = _read({"posture": "stand", "root": {"x": 0.3, "y": -0.2, "yaw": 30, "z": "auto"}}, model, floor_z=0.25)
    assert np.array_equal(auto.q, p.q)
    high, _ = _read({"posture": "stand", "root": {"z": 1.2}}, model, floor_z=0.25)
    assert high.q[2] == 1.2  # an explicit height is kept as written


def test_joints_by_bone_and_by_dof_name_agree(model):
    a, _ = _read({"posture": "stand", "joints": {"lhumerus": {"rx": -30, "rz": 10}, "rradius": {"rx": 40}}}, model)
    b, _ = _read({"posture": "stand", "joints": {"lhumerus_rx": -30, "lhumerus_rz": 10, "rradius_rx": 40}}, model)
    assert np.array_equal(a.q, b.q)
    assert a.q[model.dof_index("lhumerus_rx")] == pytest.approx(np.radians(-30))
    assert a.q[model.dof_index("lhumerus_ry")] == model.posture("stand")[model.dof_index("lhumerus_ry")]


def test_support_override(model):
    p, _ = _read({"posture": "stand", "support": ["lfoot"]}, model)
    assert p.support == ("lfoot",)
    assert _lowest(model, p.q, ("lfoot",)) == pytest.approx(0.0, abs=1e-12)


def test_the_model_files_form(model):
    """No named posture to start from (all zeros), ``support`` required, root lengths scaled
    with the model's height."""
    p, _ = _read({"support": ["lfoot", "rfoot"], "root": {"x": 0.5, "pitch": 10}}, model, named=False,
                 length_scale=1.5 / 1.75)
    assert p.name == "" and p.q[0] == pytest.approx(0.5 * 1.5 / 1.75) and p.q[4] == pytest.approx(np.radians(10))
    assert np.all(p.q[6:] == 0.0)
    with pytest.raises(ConfigError, match=r"^where.yaml: goal: missing required key 'support'$"):
        _read({"root": {"x": 0.5}}, model, named=False)
    with pytest.raises(ConfigError, match=r"^where.yaml: goal: unknown key 'posture'"):
        _read({"posture": "stand", "support": ["lfoot"]}, model, named=False)


def test_extra_keys_come_back_to_the_caller(model):
    _, rest = _read({"posture": "stand", "targets": [1]}, model, extra=("targets",))
    assert rest["targets"].keypath == "goal.targets"
    with pytest.raises(ConfigError, match=r"^where.yaml: start: unknown key 'targets'"):
        _read({"posture": "stand", "targets": [1]}, model, key="start")


def test_the_model_postures_are_balanced_and_on_the_floor(model):
    for name, q in model.postures.items():
        sup = model.posture_support[name]
        assert _lowest(model, q, sup) == pytest.approx(0.0, abs=1e-9)
        assert com_margin(model, q, sup) >= postures.COM_MARGIN


# -- bad input: one line naming the file, the key and what is wrong ---------------------------
@pytest.mark.parametrize("value, where, what", [
    ({"joints": {"lfemr": {"rx": 3}}}, "goal.joints.lfemr", "no joint 'lfemr'; did you mean 'lfemur'?"),
    ({"joints": {"lfemur_rq": 3}}, "goal.joints.lfemur_rq", "no joint 'lfemur_rq'; did you mean 'lfemur_r"),
    ({"joints": {"lfemur": {"rq": 3}}}, "goal.joints.lfemur", "unknown key 'rq'"),
    ({"joints": {"root": {"rx": 3}}}, "goal.joints.root", "no joint 'root'"),
    ({"posture": "stnd"}, "goal.posture", "did you mean 'stand'?"),
    ({"support": ["lfot"]}, "goal.support[0]", "did you mean 'lfoot'?"),
    ({"support": []}, "goal.support", "at least one contact group must support the body"),
    ({"root": {"x": 2e4}}, "goal.root.x", "expected a number in [-10000.0, 10000.0], got 20000.0"),
    ({"root": {"z": "high"}}, "goal.root.z", "expected a number, got a string"),
    ({"joints": {"lfemur": {"rx": 170}}}, "goal.joints.lfemur.rx",
     "lfemur_rx = 170 deg is outside its joint limits [-160, 20] deg"),
    ({"joints": {"lfemur_rx": 25, "rfemur_rx": 30}}, "goal.joints.lfemur_rx",
     "lfemur_rx = 25 deg is outside its joint limits [-160, 20] deg (also outside: rfemur_rx)"),
    ({"root": {"yaw": 400}}, "goal.root.yaw", "root_yaw = 400 deg is outside its joint limits [-360, 360] deg"),
])
def test_bad_postures_are_one_clear_error(model, value, where, what):
    with pytest.raises(ConfigError) as e:
        _read(value, model)
    msg = str(e.value)
    assert msg.startswith(f"where.yaml: {where}: ") and what in msg and "\n" not in msg, msg


def test_a_model_file_posture_outside_the_limits(tmp_path):
    text = model_mod.default_model_path().read_text()
    stand = text.index("  stand:")
    assert "lfemur: {rz: -20}" in text[stand:]
    bad = text[:stand] + text[stand:].replace("lfemur: {rz: -20}", "lfemur: {rz: -95}", 1)
    p = tmp_path / "human.yaml"
    p.write_text(bad)
    with pytest.raises(ConfigError, match=rf"^{p}: postures\.stand\.joints\.lfemur\.rz: lfemur_rz = -95 deg is "
                                          r"outside its joint limits \[-\d+, \d+\] deg$"):
        model_mod.load(p)


# -- the check -------------------------------------------------------------------------------
class _Block:
    """A checker with one wall at x = ``wall`` [m] in front of the body: a capsule collides
    when its front (plus the margin) passes it.  The real Checker is tested in tests/scene."""

    def __init__(self, model, wall: float):
        self.model, self.wall = model, wall

    def in_collision(self, Q, support=None, margin=0.0):
        p0, p1, r = kin.capsules(self.model, np.atleast_2d(Q))
        return np.any(np.maximum(p0[..., 0], p1[..., 0]) + r + margin > self.wall, axis=-1)

    def explain(self, q, support=None, margin=0.0):
        p0, p1, r = kin.capsules(self.model, np.asarray(q)[None])
        depth = (np.maximum(p0[0, :, 0], p1[0, :, 0]) + r + margin - self.wall)
        order = np.argsort(-depth)
        return [(self.model.capsule_names[i], "wall", float(depth[i])) for i in order if depth[i] > 0]


def _front(model, q) -> float:
    p0, p1, r = kin.capsules(model, q[None])
    return float((np.maximum(p0[0, :, 0], p1[0, :, 0]) + r).max())


def test_check_passes_a_good_posture(model):
    q = model.posture("stand")
    r = postures.check(model, _Block(model, 5.0), "goal", q, ("lfoot", "rfoot"), floor_z=0.0, clearance=0.01)
    assert r.ok and r.problem() == "" and r.within_limits and r.balanced and r.on_floor
    assert r.com_margin == pytest.approx(float(com_margin(model, q, ("lfoot", "rfoot"))))
    assert r.need == postures.COM_MARGIN and abs(r.floor_gap) < 1e-9


def test_check_names_each_failure(model):
    stand, feet = model.posture("stand"), ("lfoot", "rfoot")
    far = _Block(model, 5.0)
    q = stand.copy()
    q[model.dof_index("lfemur_rx")] = np.radians(30)
    r = postures.check(model, far, "start", q, feet)
    assert r.outside == ("lfemur_rx",) and r.problem() == "the start configuration is outside the joint limits at lfemur_rx"
    r = postures.check(model, far, "start", stand, ("lfoot",))
    assert not r.balanced and r.problem().startswith("the start configuration is not statically balanced (CoM margin -")
    assert r.problem().endswith("mm, need 10 mm)")
    raised = stand.copy()
    raised[2] += 0.005
    r = postures.check(model, far, "goal", raised, feet, floor_z=0.0)
    assert not r.on_floor and not r.ok
    assert r.problem() == ("the goal configuration does not stand on the floor: its lowest support point is 5.0 mm "
                           "from it (at most 1 mm)")
    assert postures.check(model, far, "goal", raised, feet).ok  # no floor given: not tested
    front = _front(model, stand)
    r = postures.check(model, _Block(model, front - 0.02), "goal", stand, feet)
    assert r.collides and r.problem().startswith("the goal configuration is in collision: ")
    assert "meets wall (20 mm deep)" in r.problem()
    near = _Block(model, front + 0.005)
    assert postures.check(model, near, "start", stand, feet).ok  # the start need not keep the margin
    r = postures.check(model, near, "goal", stand, feet, clearance=0.01)
    assert r.too_close and not r.collides and not r.ok
    assert r.problem().startswith("the goal configuration is within the planner's 10 mm margin of a collision, "
                                  "so no search can reach it: ")
