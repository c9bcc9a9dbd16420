"""Placing real-world meshes from YAML alone: units, up axis, crop and a floor taken from
the mesh (``humo.scene.placing``), and what ``humo scene check`` says about them."""
from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh

from humo import scene as scene_mod
from humo.cli.main import main
from humo.errors import ConfigError
from humo.model import kinematics as kin
from humo.scene import placing


def _room_mm_yup(path, floor_mm: float = 250.0):
    """A y-up room in millimetres, as a CAD export gives it: a 4 m x 4 m floor slab whose top
    is at y = floor_mm, a wall at x = 1.5 m, a block in front and to the right, and the first
    five faces repeated (a real export's duplicates).  Not watertight as a whole."""
    slab = trimesh.creation.box(extents=[4000, 20, 4000])
    slab.apply_translation([0, floor_mm - 10, 0])
    wall = trimesh.creation.box(extents=[100, 2500, 4000])
    wall.apply_translation([1500, floor_mm + 1250, 0])
    block = trimesh.creation.box(extents=[400, 800, 400])
    block.apply_translation([800, floor_mm + 400, 800])  # file z = +0.8 m -> world y = -0.8 m
    m = trimesh.util.concatenate([slab, wall, block])
    m = trimesh.util.concatenate([m, trimesh.Trimesh(m.vertices, m.faces[:5])])
    m.export(path)


ROOM = """\
name: room
floor: {from_mesh: room}
obstacles:
  - name: room
    type: mesh
    file: room.stl
    units: mm
    up: y
start: {posture: stand}
goal: {posture: stand, root: {x: 0.3}}
"""


@pytest.fixture
def room(tmp_path):
    _room_mm_yup(tmp_path / "room.stl")
    p = tmp_path / "room.yaml"
    p.write_text(ROOM)
    return p


def test_a_mm_y_up_mesh_with_its_own_floor(room, model, caplog):
    with caplog.at_level(logging.WARNING, logger="humo.scene.loader"):
        sc = scene_mod.load(room, model)
    assert "room.stl: dropping 5 duplicate faces" in caplog.text
    ob = sc.obstacle("room")
    # millimetres -> metres, file y -> world z, file z -> world -y (x stays forward)
    assert np.allclose(ob.mesh.bounds, [[-2.0, -2.0, 0.23], [2.0, 2.0, 2.75]], atol=1e-9)
    block = ob.mesh.vertices[(ob.mesh.vertices[:, 0] > 0.55) & (ob.mesh.vertices[:, 0] < 1.05)]
    assert np.allclose([block[:, 1].min(), block[:, 1].max()], [-1.0, -0.6])
    assert sc.floor_z == pytest.approx(0.25) and sc.floor_from == "room"
    assert sc.floor_dropped == 2 and len(ob.mesh.faces) == 3 * 12 - 2  # the slab's top left out
    assert not ob.watertight
    low = min(kin.contact_points(sc.model(model), sc.start, s)[:, 2].min() for s in sc.start_support)
    assert low == pytest.approx(0.25)  # z: auto stands the feet on the mesh's floor


def test_scene_check_reports_placed_bounds_and_the_floor(room, capsys):
    assert main(["scene", "check", str(room)]) == 0
    out = capsys.readouterr().out
    assert "room           mesh               34 triangles  surface (not watertight)" in out
    assert "bounds [-2.0, -2.0, 0.23]..[2.0, 2.0, 2.75] m" in out
    assert "floor: z = 0.250 m from room (2 floor triangles left out of collision)" in out
    assert "start: collision-free" in out and out.rstrip().endswith("ok")


def test_without_from_mesh_the_soles_meet_the_mesh_floor(room, capsys):
    # a floor height guessed 1 cm low: the soles stand 1 cm deep in the mesh's own floor
    room.write_text(ROOM.replace("floor: {from_mesh: room}", "floor: {height: 0.24}"))
    assert main(["scene", "check", str(room)]) == 1
    out = capsys.readouterr().out
    assert "start: IN COLLISION: " in out and "foot - room" in out


def test_crop_drops_the_triangles_outside_the_box(room, model, caplog):
    room.write_text(ROOM.replace("    up: y\n", "    up: y\n    crop: {lo: [0.5, -1.5, 0.0], hi: [2.5, 1.5, 3.0]}\n"))
    sc = scene_mod.load(room, model)
    ob = sc.obstacle("room")
    # A face whose box meets the crop box is kept whole.  Dropped: the faces at y = +-2 m of
    # the slab and the wall (4 + 4), the slab's face at x = -2 m (2); the slab's top is the
    # floor (2 more).  The block (x 0.6..1.0, y -1.0..-0.6) is kept whole.
    assert len(ob.mesh.faces) == 34 - 10 and sc.floor_dropped == 2
    room.write_text(ROOM.replace("    up: y\n", "    up: y\n    crop: {lo: [1.2, -1.5, 0.3], hi: [2.5, 1.5, 3.0]}\n")
                    .replace("floor: {from_mesh: room}", "floor: {height: 0.25}"))
    assert len(scene_mod.load(room, model).obstacle("room").mesh.faces) == 12 - 6  # the wall, less its faces at y = +-2 m and z = 0.25 m
    room.write_text(ROOM.replace("    up: y\n", "    up: y\n    crop: {lo: [5, 5, 5], hi: [6, 6, 6]}\n"))
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.crop: the crop box .* holds none of the mesh's triangles"):
        scene_mod.load(room, model)


@pytest.mark.parametrize("units, factor", [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0), ("inch", 0.0254), ("ft", 0.3048)])
def test_units(units, factor):
    cube = trimesh.creation.box(extents=[10.0, 10.0, 10.0])
    cube.apply_transform(placing.placement(units, "z"))
    assert np.allclose(cube.extents, 10.0 * factor)
    assert cube.is_watertight and cube.volume > 0


@pytest.mark.parametrize("edit, where, what", [
    (("units: mm", "units: mmm"), "obstacles[0].units", "did you mean 'mm'?"),
    (("up: y", "up: x"), "obstacles[0].up", "'x' is not one of z, y"),
    (("floor: {from_mesh: room}", "floor: {from_mesh: rom}"), "floor.from_mesh", "did you mean 'room'?"),
    (("floor: {from_mesh: room}", "floor: {from_mesh: room, height: 0}"), "floor", "give either 'height'"),
    (("    up: y\n", "    up: y\n    crop: {lo: [0, 0, 0], hi: [1, -1, 1]}\n"), "obstacles[0].crop.hi", "must exceed"),
    (("    up: y\n", ""), "floor.from_mesh", "no horizontal upward-facing surface"),  # z-up: the slab stands on edge
])
def test_bad_placing_names_file_and_key(room, model, edit, where, what):
    room.write_text(ROOM.replace(*edit))
    with pytest.raises(ConfigError) as e:
        scene_mod.load(room, model)
    msg = str(e.value)
    assert msg.startswith(f"{room}: {where}: ") and what in msg and "\n" not in msg


def test_only_meshes_take_units_up_and_crop(tmp_path, model):
    p = tmp_path / "s.yaml"
    p.write_text("name: t\nobstacles:\n  - {name: b, type: box, params: {size: [0.2, 0.2, 0.2]}, up: y}\n"
                 "start: {posture: stand}\ngoal: {posture: stand}\n")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.up: only type 'mesh' takes 'up'"):
        scene_mod.load(p, model)


PLAN = """\
name: room
floor: {from_mesh: room}
bounds: {lo: [-0.2, -0.2, 0.6], hi: [0.2, 0.2, 1.4]}
obstacles:
  - {name: room, type: mesh, file: room.stl, units: mm, up: y}
start: {posture: stand}
goal:
  posture: stand
  targets: [{frame: rhand, position: [0.45, -0.45, 1.15]}]
task: {time_limit: 20, seed: 0}
"""


def test_a_mm_y_up_mesh_with_its_own_floor_plans(room, tmp_path, monkeypatch, capsys):
    """The issue's case: a CAD export in millimetres, y up, with its own floor 25 cm above
    the origin, planned and checked from a 10-line YAML and nothing else."""
    monkeypatch.setenv("HUMO_CACHE", str(tmp_path / "cache"))
    room.write_text(PLAN)
    out = tmp_path / "hmp.npz"
    assert main(["plan", str(room), "-o", str(out)]) == 0
    assert main(["check", str(out)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("PASS")
    from humo import model as model_mod
    from humo.io import artifacts

    art = artifacts.load(out)
    m = model_mod.load()
    for q in (art.q[0], art.q[-1]):  # standing on the mesh's floor, not on z = 0
        low = min(kin.contact_points(m, q, s)[:, 2].min() for s in ("lfoot", "rfoot"))
        assert low == pytest.approx(0.25, abs=1e-3)
    assert np.linalg.norm(kin.frame_points(m, art.q[-1], "rhand") - [0.45, -0.45, 1.15]) < 0.02


def test_a_rough_scanned_floor(tmp_path, model):
    """A scan's floor: a 4 m x 4 m grid of 5 cm cells whose heights vary by up to 3 mm (faces
    tilted up to a few degrees) around 0.1 m, and a box standing on it."""
    rng = np.random.default_rng(0)
    n = 81
    x, y = np.meshgrid(np.linspace(-2, 2, n), np.linspace(-2, 2, n), indexing="ij")
    z = 0.1 + rng.uniform(-0.003, 0.003, x.shape)
    V = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    v0 = (i * n + j).ravel()
    F = np.concatenate([np.stack([v0, v0 + n, v0 + n + 1], 1), np.stack([v0, v0 + n + 1, v0 + 1], 1)])
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.5])
    box.apply_translation([1.0, 0.0, 0.35])
    trimesh.util.concatenate([trimesh.Trimesh(V, F, process=False), box]).export(tmp_path / "scan.ply")
    p = tmp_path / "scan.yaml"
    p.write_text(ROOM.replace("room.stl", "scan.ply").replace("    units: mm\n    up: y\n", ""))
    sc = scene_mod.load(p, model)
    assert sc.floor_z == pytest.approx(0.1, abs=5e-4)
    assert sc.floor_dropped == len(F)  # every floor face, rough as it is; the box's top (0.6 m) kept
    assert len(sc.obstacle("room").mesh.faces) == 12
