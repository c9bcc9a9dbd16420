"""Blender reads humo's BVH and glTF files as intended: joint positions after Blender's own
importers match humo's FK.  Runs where the `bpy` wheel (Blender as a Python module, ~1 GB,
Python 3.11) is installed; skips otherwise."""
from __future__ import annotations

import numpy as np
import pytest

from humo.export.bvh import write_bvh
from humo.export.gltf import write_glb
from humo.kinematics import fk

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
    assert bpy.context.scene.render.fps == 30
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
