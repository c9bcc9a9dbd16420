"""``humo scene check`` and ``humo plan`` apply the same start/goal check
(humo.plan.planner.endpoint_checks, built on humo.model.postures.check): a scene one fails,
the other fails with the very sentence the check gives; a goal with a CoM margin of 1.5 cm
(which scene check used to fail at its 2 cm) passes both; a posture outside the joint limits
is one ``error: FILE: KEY: ...`` line from both commands."""
from __future__ import annotations

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.cli.main import main
from humo.collision import Checker
from humo.errors import PlanningFailed
from humo.model import postures
from humo.plan.planner import PlannerConfig, endpoint_checks, plan

SCENE = """\
name: ends
obstacles:
  - {{name: block, type: box, params: {{size: [0.4, 0.4, 0.4]}}, pose: {{translation: [{bx}, 0.0, 0.2]}}}}
start: {start}
goal: {goal}
task: {{time_limit: 20, seed: 0}}
"""


@pytest.fixture
def write(tmp_path, monkeypatch):
    monkeypatch.setenv("HUMO_CACHE", str(tmp_path / "cache"))

    def make(start="{posture: stand}", goal="{posture: stand, root: {x: 0.05}}", bx=1.2):
        p = tmp_path / "ends.yaml"
        p.write_text(SCENE.format(start=start, goal=goal, bx=bx))
        return p

    return make


def _checks(p, model):
    sc = scene_mod.load(p, model)
    m = sc.model(model)
    ch = Checker(sc, m, h_min=0.02)
    return sc, ch, endpoint_checks(sc, m, ch, sc.start, sc.goal)


def _stand_z(model) -> float:
    return float(model.posture("stand")[2])


CASES = {
    # the start on one foot: the CoM is between the feet, outside the left sole
    "start on one foot": (dict(start="{{posture: stand, support: [lfoot]}}"), 0, "start: NOT statically balanced"),
    # the goal 20 mm above the floor (its z written out)
    "goal in the air": (dict(goal="{{posture: stand, root: {{x: 0.05, z: {z:.6f}}}}}"), 1,
                        "goal: NOT statically balanced"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_scene_check_and_plan_fail_alike(write, model, capsys, case):
    kw, which, line = CASES[case]
    kw = {k: v.format(z=_stand_z(model) + 0.02) for k, v in kw.items()}
    p = write(**kw)
    sc, ch, checks = _checks(p, model)
    r = checks[which]
    assert not r.ok and r.problem()
    assert main(["scene", "check", str(p)]) == 1
    out = capsys.readouterr().out
    assert line in out and out.rstrip().endswith("FAILED")
    with pytest.raises(PlanningFailed) as e:
        plan(sc, model, seed=0, time_limit=20.0, checker=ch)
    assert str(e.value) == r.problem()
    assert all(c.ok for k, c in enumerate(checks) if k != which)


def test_a_goal_inside_the_search_margin_fails_both(write, model, capsys):
    """A goal 5 mm from the block: clear, but inside the planner's 10 mm margin (scene check
    used to call it ok, and plan then stopped on it)."""
    p = write()
    sc = scene_mod.load(p, model)
    far = float(Checker(sc, sc.model(model), h_min=0.02).clearance(sc.goal[None])[0])
    p = write(bx=f"{1.2 - far + 0.005:.6f}")
    sc, ch, (start, goal) = _checks(p, model)
    assert start.ok and goal.too_close and not goal.collides
    assert main(["scene", "check", str(p)]) == 1
    out = capsys.readouterr().out
    assert "goal: collision-free (clearance 0.5 cm) but WITHIN the planner's 10 mm margin" in out and "- block" in out
    with pytest.raises(PlanningFailed) as e:
        plan(sc, model, seed=0, time_limit=20.0, checker=ch)
    assert str(e.value) == goal.problem() and "meets block" in str(e.value)


def test_one_com_margin(write, model, capsys):
    """A goal leaning back with a CoM margin of about 1.5 cm: above the one margin (1 cm, the
    planner's), so scene check passes it and plan plans it."""
    assert PlannerConfig().margin == postures.COM_MARGIN == 0.01
    p = write(goal="{posture: stand, joints: {upperback: {rx: -20}}}")
    sc, ch, (start, goal) = _checks(p, model)
    assert 0.012 < goal.com_margin < 0.019 and start.ok and goal.ok
    assert main(["scene", "check", str(p)]) == 0
    out = capsys.readouterr().out
    assert "goal: statically balanced (CoM margin 1.5 cm, need 1;" in out
    res = plan(sc, model, seed=0, time_limit=20.0, checker=ch)
    assert np.allclose(res.q[-1], sc.goal, atol=1e-6)


@pytest.mark.parametrize("command", [["scene", "check"], ["plan"]])
def test_a_posture_outside_the_limits_is_one_error_line(write, tmp_path, capsys, command):
    p = write(goal="{posture: stand, joints: {lfemur: {rx: 40}}}")
    argv = command + [str(p)] + (["-o", str(tmp_path / "hmp.npz")] if command == ["plan"] else [])
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.err == (f"error: {p}: goal.joints.lfemur.rx: lfemur_rx = 40 deg is outside its joint limits "
                       f"[-160, 20] deg\n")
    assert not (tmp_path / "hmp.npz").exists()
