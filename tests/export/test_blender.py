"""Blender reads humo's BVH and glTF files as intended: joint positions after Blender's own
importers match humo's FK, and a BVH sets Blender's scene to exactly its frame rate.  Runs
where the `bpy` wheel (Blender 4.5 as a Python module, ~800 MB, Python 3.11) is installed
(`make test-blender` installs it); skips otherwise, unless HUMO_REQUIRE_BPY=1 (as
`make test-blender` sets once bpy is installed), where a missing bpy is a failure."""
from __future__ import annotations

import os

import numpy as np
import pytest

from humo.export.bvh import write_bvh
from humo.export.gltf import write_glb
from humo.export.timing import resample
from humo.kinematics import fk

if os.environ.get("HUMO_REQUIRE_BPY") == "1":
    import bpy  # noqa: F401  a failure here is a failure of the test, not a skip
else:
    bpy = pytest.importorskip("bpy")

# Both importers' defaults turn a y-up file into Blender's z-up world the same way:
# Blender (x, y, z) = (y, -x, z) in humo's axes.
_TO_BLENDER = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]])


@pytest.fixture
def motion(model):
    Q = np.linspace(model.posture("stand"), model.posture("crouch"), 10)
    Q[:, 3] = np.linspace(0.0, 2.0, 10)  # turning
    Q[:, 0] = np.linspace(0.0, 1.0, 10)  # and walking forward
    return Q


def test_blender_bvh_import(model, motion, tmp_path):
    path = tmp_path / "m.bvh"
    write_bvh(path, model, motion)  # 30 fps, metres, y up
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(path), update_scene_fps=True)  # default scale, axes
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    assert sorted(b.name for b in arm.pose.bones) == sorted(model.body_names)
    assert bpy.context.scene.render.fps == 30 and bpy.context.scene.render.fps_base == 1.0  # 30.000 fps
    X = fk(model, motion)[:, :, :3, 3] @ _TO_BLENDER.T
    for k in range(len(motion)):
        bpy.context.scene.frame_set(bpy.context.scene.frame_start + k)
        for b, name in enumerate(model.body_names):
            head = np.array(arm.matrix_world @ arm.pose.bones[name].head)
            assert np.allclose(head, X[k, b], atol=1e-5), (k, name)


def test_blender_gltf_import(model, motion, tmp_path, scene_obstacles):
    path = tmp_path / "m.glb"
    write_glb(path, model, motion, None, obstacles=scene_obstacles[:2], floor_z=0.0)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(path))
    objs = {o.name: o for o in bpy.context.scene.objects}
    assert {"table", "shelf", "floor"} <= set(objs) and set(model.body_names) <= set(objs)
    fps = bpy.context.scene.render.fps
    X = fk(model, motion)[:, :, :3, 3] @ _TO_BLENDER.T
    for k in range(len(motion)):
        f = k / 30.0 * fps  # the importer puts time 0 at frame 0
        bpy.context.scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        for b, name in enumerate(model.body_names):
            assert np.allclose(np.array(objs[name].matrix_world.translation), X[k, b], atol=1e-5), (k, name)


def _timed(motion):
    """The motion on a non-uniform clock (slow, then fast): 1.3 s over 10 configurations."""
    return np.cumsum(np.r_[0.0, np.linspace(0.2, 0.09, len(motion) - 1)])


@pytest.mark.parametrize("fps", [30, 24])
def test_blender_bvh_import_of_a_timed_motion(model, motion, tmp_path, fps):
    """A time-warped motion: Blender's scene runs at exactly ``fps`` (fps_base 1, not a
    "custom" rate), the action spans every written frame, and frame k shows the motion at
    k / fps s, the last one holding the end posture."""
    t = _timed(motion)
    path = tmp_path / "t.bvh"
    info = write_bvh(path, model, motion, t, fps=fps)
    assert info.frames == int(np.ceil(t[-1] * fps)) + 1
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(path), update_scene_fps=True, update_scene_duration=True)
    scene = bpy.context.scene
    assert scene.render.fps == fps and scene.render.fps_base == 1.0
    arm = next(o for o in scene.objects if o.type == "ARMATURE")
    first, last = arm.animation_data.action.frame_range
    assert (int(first), int(last)) == (scene.frame_start, scene.frame_start + info.frames - 1)
    at = np.arange(info.frames) / fps
    X = fk(model, resample(motion, t, at))[:, :, :3, 3] @ _TO_BLENDER.T
    for k in range(info.frames):
        scene.frame_set(scene.frame_start + k)
        for b, name in enumerate(model.body_names):
            head = np.array(arm.matrix_world @ arm.pose.bones[name].head)
            assert np.allclose(head, X[k, b], atol=1e-5), (k, name)


def test_blender_gltf_import_of_a_timed_motion(model, motion, tmp_path):
    """glTF keeps the motion's own key times (no resampling): Blender shows configuration k
    at time t[k], at its scene rate."""
    t = _timed(motion)
    path = tmp_path / "t.glb"
    write_glb(path, model, motion, t)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(path))
    objs = {o.name: o for o in bpy.context.scene.objects}
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    X = fk(model, motion)[:, :, :3, 3] @ _TO_BLENDER.T
    for k in range(len(motion)):
        f = t[k] * fps
        bpy.context.scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        for b, name in enumerate(model.body_names):
            assert np.allclose(np.array(objs[name].matrix_world.translation), X[k, b], atol=1e-5), (k, name)


def test_blender_reads_the_hmt2_of_humo_run(model, tmp_path, shared_dir):
    """What `humo run` writes opens in Blender: its HMT-II's BVH at exactly 30 fps, every
    joint where humo's FK puts the resampled motion."""
    from pathlib import Path

    from humo.cli.main import main
    from humo.io import artifacts

    scene = Path(__file__).resolve().parents[2] / "scenes" / "picking.yaml"
    out = tmp_path / "run"
    assert main(["-q", "run", str(scene), "--mocap", str(shared_dir / "cmu"), "-o", str(out)]) == 0
    hmt2 = artifacts.load(out / "hmt2.npz", "HMT-II")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(out / "hmt2.bvh"), update_scene_fps=True, update_scene_duration=True)
    scene_b = bpy.context.scene
    assert scene_b.render.fps == 30 and scene_b.render.fps_base == 1.0
    arm = next(o for o in scene_b.objects if o.type == "ARMATURE")
    n = int(np.ceil((hmt2.t[-1] - hmt2.t[0]) * 30)) + 1
    at = hmt2.t[0] + np.arange(n) / 30
    X = fk(model, resample(hmt2.q, hmt2.t, at))[:, :, :3, 3] @ _TO_BLENDER.T
    for k in range(0, n, 7):
        scene_b.frame_set(scene_b.frame_start + k)
        for b, name in enumerate(model.body_names):
            head = np.array(arm.matrix_world @ arm.pose.bones[name].head)
            assert np.allclose(head, X[k, b], atol=1e-4), (k, name)
