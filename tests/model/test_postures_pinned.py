"""The shared posture reader gives the very configurations the two readers it replaced gave
(``skeleton._read_postures`` and ``scene.loader._configuration``): the model's postures at
two heights, the four benchmark scenes' start and goal, and scene variants that use every
form (a named posture, root, joints by bone and by DOF name, a support override, a raised
floor).  ``postures_before.json`` was written by the old code, before the change."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from humo import model as model_mod
from humo import scene as scene_mod

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
BEFORE = json.loads((HERE / "postures_before.json").read_text())

SCENE = """\
name: variant
{floor}obstacles:
  - name: block
    type: box
    params: {{size: [0.4, 0.4, 0.4]}}
    pose: {{translation: [1.5, 0.0, 0.2]}}
start: {start}
goal: {goal}
"""
#: (floor line, start, goal) of the variants
VARIANTS = {
    "plain": ("", "{posture: stand}", "{posture: stand, root: {x: 0.1}}"),
    "default_posture": ("", "{root: {x: -0.2, y: 0.3, yaw: 30}}", "{posture: crouch, root: {z: auto}}"),
    "joints": ("", "{posture: stand, joints: {lhumerus: {rx: -30, rz: 10}, rradius_rx: 40}}",
               "{posture: bend, joints: {lowerback: {rx: 10}}, root: {x: 0.2, pitch: 3, roll: -2}}"),
    "support": ("", "{posture: kneel}", "{posture: stand, support: [lfoot], root: {y: -0.1}}"),
    "floor": ("floor: {height: 0.3}\n", "{posture: stand, root: {x: 0.05}}",
              "{posture: t-pose, joints: {lfemur_rx: -10}}"),
    "explicit_z": ("", "{posture: stand, root: {z: 0.95}}", "{posture: stand, root: {x: 0.1, z: auto}}"),
}


def variant_text(name: str) -> str:
    floor, start, goal = VARIANTS[name]
    return SCENE.format(floor=floor, start=start, goal=goal)


def test_model_postures_are_unchanged():
    m = model_mod.load()
    small = model_mod.load(height=1.5, mass=60.0)
    assert list(m.postures) == list(BEFORE["model"])
    for name, q in BEFORE["model"].items():
        assert np.array_equal(m.postures[name], np.array(q)), name
        assert np.array_equal(small.postures[name], np.array(BEFORE["model_1.5m"][name])), name
        assert list(m.posture_support[name]) == BEFORE["support"][name]


@pytest.mark.parametrize("name", sorted(BEFORE["scenes"]))
def test_benchmark_start_and_goal_are_unchanged(model, name):
    sc = scene_mod.load(REPO / "scenes" / f"{name}.yaml", model)
    want = BEFORE["scenes"][name]
    assert np.array_equal(sc.start, np.array(want["start"]))
    assert np.array_equal(sc.goal, np.array(want["goal"]))
    assert list(sc.start_support) == want["start_support"] and list(sc.goal_support) == want["goal_support"]


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_scene_forms_are_unchanged(tmp_path, model, name):
    p = tmp_path / f"{name}.yaml"
    p.write_text(variant_text(name))
    sc = scene_mod.load(p, model)
    want = BEFORE["variants"][name]
    assert np.array_equal(sc.start, np.array(want["start"]))
    assert np.array_equal(sc.goal, np.array(want["goal"]))
    assert list(sc.start_support) == want["start_support"] and list(sc.goal_support) == want["goal_support"]
