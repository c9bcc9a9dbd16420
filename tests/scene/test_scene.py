"""Scene files: the four benchmark scenes load with the paper's counts and valid start and
goal configurations; bad files fail with one line naming the file, the key path and what was
expected; ``humo scene check`` reports and exits 0 / 1 / 2."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from humo import kinematics as kin
from humo import scene as scene_mod
from humo.cli.main import main
from humo.errors import ConfigError
from humo.motion.balance import com_margin

SCENES = Path(__file__).resolve().parents[2] / "scenes"
# Table 1 of the paper: obstacles and triangles (within 10 %); More Bending is ours.
TABLE1 = {"picking": (4, 7967), "placing": (5, 52810), "walk_bend": (7, 372609)}


@pytest.fixture(scope="module")
def scenes(model):
    return {p.stem: scene_mod.load(p, model) for p in sorted(SCENES.glob("*.yaml"))}


def test_the_four_benchmarks_exist(scenes):
    assert set(scenes) == {"picking", "placing", "walk_bend", "more_bending"}


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_table1_counts(scenes, name):
    sc = scenes[name]
    n_obst, n_tri = TABLE1[name]
    assert len(sc.obstacles) == n_obst
    assert abs(sc.triangle_count() - n_tri) <= 0.1 * n_tri
    assert sc.triangle_count() == sum(len(o.mesh.faces) for o in sc.obstacles)


@pytest.mark.parametrize("name", ["picking", "placing", "walk_bend", "more_bending"])
def test_start_and_goal_are_valid(scenes, model, name):
    sc = scenes[name]
    m = sc.model(model)
    assert len(sc.held) >= 1 and m.mass > model.mass  # held objects add mass ...
    assert sum(n.startswith("held:") for n in m.capsule_names) >= 1  # ... and capsules
    for q, sup in ((sc.start, sc.start_support), (sc.goal, sc.goal_support)):
        assert q.shape == (38,) and np.all(np.isfinite(q))
        assert m.within_limits(q)
        assert com_margin(m, q, sup) >= 0.02
        low = min(kin.contact_points(m, q, s)[:, 2].min() for s in sup)
        assert abs(low - sc.floor_z) < 1e-6
        assert np.all(q[:3] >= sc.bounds[0]) and np.all(q[:3] <= sc.bounds[1])
    for t in sc.goal_targets:  # the authored goal reaches its targets
        assert np.linalg.norm(kin.frame_points(m, sc.goal, t.frame) - t.position) < 0.01


def test_obstacles_are_posed_solids(scenes):
    sc = scenes["walk_bend"]
    car = sc.obstacle("car")
    assert car.watertight and car.parts and car.kind == "car"
    # Posed: the car was rotated -90 degrees about z and moved to x = 2.075, y = 0.3.
    lo, hi = car.mesh.bounds
    assert np.allclose([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2], [2.075, 0.3], atol=0.02)
    assert hi[1] - lo[1] == pytest.approx(4.2, abs=0.01)  # its length now runs along y
    assert sc.locomotion == "walk" and scenes["picking"].locomotion is None
    assert scenes["picking"].time_limit == 60 and scenes["walk_bend"].seed == 3


def test_rounded_box_is_rounded():
    from humo.scene.primitives import rounded_box

    m = rounded_box([1.0, 0.6, 0.1], 0.05, detail=8)
    assert m.is_watertight and m.volume > 0
    # A rounded slab: its volume is the box minus the edge material the rounding removes.
    assert m.volume == pytest.approx(1.0 * 0.6 * 0.1 - (1 - math.pi / 4) * 0.05**2 * 2 * (1.0 + 0.6 - 4 * 0.05) * 2, rel=0.02)
    assert np.allclose(m.bounds, [[-0.5, -0.3, -0.05], [0.5, 0.3, 0.05]], atol=1e-9)


# -- bad files -------------------------------------------------------------------------------
GOOD = """\
name: tiny
obstacles:
  - name: block
    type: box
    params: {size: [0.4, 0.4, 0.4]}
    pose: {translation: [1.0, 0.0, 0.2]}
start: {posture: stand}
goal: {posture: stand, root: {x: 0.1}}
"""


def _write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_minimal_scene_loads(tmp_path, model):
    sc = scene_mod.load(_write(tmp_path, GOOD), model)
    assert sc.name == "tiny" and len(sc.obstacles) == 1 and sc.triangle_count() == 12
    assert sc.start_support == ("lfoot", "rfoot") and sc.goal[0] == pytest.approx(0.1)
    assert sc.time_limit == 60.0 and sc.seed == 0 and sc.goal_targets == () and sc.held == ()


@pytest.mark.parametrize("edit, where, what", [
    (("    type: box", "    tpye: box"), "obstacles[0]", "unknown key 'tpye'; did you mean 'type'?"),
    (("    type: box", "    type: bx"), "obstacles[0].type", "did you mean 'box'?"),
    (("[0.4, 0.4, 0.4]", "[0.4, 0.4]"), "obstacles[0].params.size", "expected a list of 3 numbers"),
    (("[0.4, 0.4, 0.4]", "[0.4, .nan, 0.4]"), "obstacles[0].params.size[1]", "expected a finite number"),
    (("translation: [1.0, 0.0, 0.2]", "translation: [1.0, .inf, 0.2]"), "obstacles[0].pose.translation[1]", "finite"),
    (("translation: [1.0, 0.0, 0.2]", "translation: [1.0, zero, 0.2]"), "obstacles[0].pose.translation[1]", "expected a number, got a string"),
    (("params: {size: [0.4, 0.4, 0.4]}", "params: {sise: [0.4, 0.4, 0.4]}"), "obstacles[0].params", "did you mean 'size'?"),
    (("start: {posture: stand}", "start: {posture: stnd}"), "start.posture", "did you mean 'stand'?"),
    (("goal: {posture: stand, root: {x: 0.1}}", "goal: {posture: stand, joints: {lfemur: {rq: 3}}}"), "goal.joints.lfemur", "unknown key 'rq'"),
    (("goal: {posture: stand, root: {x: 0.1}}", "goal: {posture: stand, targets: [{frame: lhnd, position: [0, 0, 1]}]}"), "goal.targets[0].frame", "did you mean 'lhand'?"),
    (("name: tiny\n", "name: tiny\nflor: {height: 0}\n"), "<document>", "did you mean 'floor'?"),
])
def test_bad_values_name_file_and_key(tmp_path, model, edit, where, what):
    p = _write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(ConfigError) as e:
        scene_mod.load(p, model)
    msg = str(e.value)
    assert msg.startswith(f"{p}: {where}: ") and what in msg and "\n" not in msg


def test_degenerate_generated_obstacle(tmp_path, model):
    # lengths in range, but a top thicker than the table is high leaves legs of no volume
    text = GOOD.replace("    type: box\n    params: {size: [0.4, 0.4, 0.4]}", "    type: table\n    params: {length: 1.0, width: 1.0, height: 0.7, thickness: 0.8}")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.params: .*degenerate table"):
        scene_mod.load(_write(tmp_path, text), model)
    text = GOOD.replace("    type: box\n    params: {size: [0.4, 0.4, 0.4]}", "    type: table\n    params: {length: 0.0, width: 1.0, height: 0.7}")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.params\.length: expected a number in \[0.0001, 100.0\], got 0.0"):
        scene_mod.load(_write(tmp_path, text), model)


def test_missing_mesh_file(tmp_path, model):
    text = GOOD.replace("    type: box\n    params: {size: [0.4, 0.4, 0.4]}", "    type: mesh\n    file: meshes/none.stl")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.file: mesh file 'meshes/none.stl' not found"):
        scene_mod.load(_write(tmp_path, text), model)


def test_degenerate_mesh_file(tmp_path, model):
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")  # zero area
    text = GOOD.replace("    type: box\n    params: {size: [0.4, 0.4, 0.4]}", "    type: mesh\n    file: flat.obj")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.file: .*(degenerate|no triangles)"):
        scene_mod.load(_write(tmp_path, text), model)


def test_mesh_files_relative_to_the_yaml(tmp_path, model):
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[0.2, 0.2, 0.2]).export(tmp_path / "meshes" / "cube.stl")
    plane = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 3, 2]])
    plane.export(tmp_path / "meshes" / "sheet.ply")
    text = GOOD.replace(
        "  - name: block\n    type: box\n    params: {size: [0.4, 0.4, 0.4]}\n    pose: {translation: [1.0, 0.0, 0.2]}",
        "  - name: cube\n    type: mesh\n    file: meshes/cube.stl\n    pose: {translation: [1.0, 0.0, 0.1]}\n    scale: 2.0\n"
        "  - name: sheet\n    type: mesh\n    file: meshes/sheet.ply\n    pose: {translation: [1.5, 0.0, 1.0], rotation: {x: 90}}")
    sc = scene_mod.load(_write(tmp_path, text), model)
    cube, sheet = sc.obstacles
    assert cube.watertight and np.allclose(cube.mesh.extents, [0.4, 0.4, 0.4])
    assert not sheet.watertight and sheet.parts == ()  # an open surface: no inside
    assert np.allclose(sheet.mesh.bounds[:, 1], [0.0, 0.0])  # rotated into the x-z plane


def test_unreadable_yaml(tmp_path, model):
    with pytest.raises(ConfigError, match="invalid YAML"):
        scene_mod.load(_write(tmp_path, "name: [unclosed\n"), model)


# -- the command -----------------------------------------------------------------------------
def test_scene_check_passes_on_picking(capsys):
    assert main(["scene", "check", str(SCENES / "picking.yaml")]) == 0
    out = capsys.readouterr().out
    assert "4 obstacles, 7,636 triangles" in out
    assert "start: collision-free" in out and "goal: collision-free" in out
    assert out.count("within joint limits") == 2 and out.count("statically balanced (") == 2
    assert out.rstrip().endswith("ok")


def test_scene_check_names_what_collides(tmp_path, capsys):
    text = GOOD.replace("translation: [1.0, 0.0, 0.2]", "translation: [0.1, 0.25, 0.9]")  # the block meets the left arm
    assert main(["scene", "check", str(_write(tmp_path, text))]) == 1
    out = capsys.readouterr().out
    assert "start: IN COLLISION:" in out and "- block (" in out and "cm deep" in out
    assert out.rstrip().endswith("FAILED")


def test_scene_check_bad_file_is_one_line(tmp_path, capsys):
    p = _write(tmp_path, GOOD.replace("[0.4, 0.4, 0.4]", "[0.4, -1, 0.4]"))
    assert main(["scene", "check", str(p)]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.startswith(f"error: {p}: obstacles[0].params.size") and cap.err.count("\n") == 1
