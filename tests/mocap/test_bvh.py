"""BVH reader: the real Daz-named CMU conversion, any channel order (checked against scipy),
the rest frame, broken frames and errors."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mocap_helpers import TINY_BVH, write_bvh
from scipy.spatial.transform import Rotation

from humo.errors import MocapError
from humo.mocap.bvh import read_bvh


def test_daz_conversion(cmu_bvh):
    m = read_bvh(cmu_bvh / "02_01.bvh")
    sk = m.skeleton
    assert sk.n_joints == 43 and sk.names[0] == "hip"
    assert m.n_frames == 343  # 344 in the file, frame 0 is the rest pose
    assert "rest pose" in " ".join(m.notes)
    assert m.fps == 120.0
    np.testing.assert_allclose(sk.offset[sk.index("abdomen")], [0, 20.6881, -0.73152])
    np.testing.assert_allclose(sk.tail[sk.index("lForeArm")], [22.5879, 0.773209, 7.07136])  # -> lHand
    np.testing.assert_allclose(sk.tail[sk.index("lFoot")], [1.1221, -3.69964, 12.103])      # End Site
    # the first kept frame is the file's second line: hip position and Z Y X rotation
    np.testing.assert_allclose(m.root[0], [55.6924, 84.8974, -160.488])
    z, y, x = np.radians([-3.0091, -9.8219, -2.4897])
    np.testing.assert_allclose(m.local[0, 0], Rotation.from_euler("ZYX", [z, y, x]).as_matrix(), atol=1e-12)
    # the file's own frame count and rest frame when asked to keep it
    full = read_bvh(cmu_bvh / "02_01.bvh", drop_rest_frame=False)
    assert full.n_frames == 344


ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


@settings(max_examples=25, deadline=None)
@given(orders=st.lists(st.sampled_from(ORDERS), min_size=4, max_size=4), seed=st.integers(0, 2**31))
def test_any_channel_order_reads_back(tmp_path_factory, orders, seed):
    """Random rotations written with random per-joint channel orders (Euler angles from scipy)
    read back as the same rotation matrices."""
    rng = np.random.default_rng(seed)
    T, J = 5, 4
    local = Rotation.random(T * J, random_state=rng.integers(2**31)).as_matrix().reshape(T, J, 3, 3)
    root = rng.normal(size=(T, 3)) * 10
    offsets = rng.normal(size=(J, 3))
    p = write_bvh(tmp_path_factory.mktemp("bvh") / "r.bvh", ["a", "b", "c", "d"], [-1, 0, 1, 1], offsets,
                  {2: np.ones(3), 3: np.ones(3)}, orders, root, local)
    m = read_bvh(p, drop_rest_frame=False)
    np.testing.assert_allclose(m.local, local, atol=2e-6)
    np.testing.assert_allclose(m.root, root + offsets[0], atol=1e-5)


def test_world_positions_follow_offsets(tmp_path):
    p = tmp_path / "t.bvh"
    p.write_text(TINY_BVH)
    m = read_bvh(p, drop_rest_frame=False)
    P = m.world_positions()
    R0 = m.world_rotations()[:, 0]
    np.testing.assert_allclose(P[:, 1], m.root + np.einsum("tij,j->ti", R0, [3.0, -1.0, 0.5]), atol=1e-12)
    assert m.fps == 120.0


def test_brace_on_the_joint_line(tmp_path):
    p = tmp_path / "t.bvh"
    p.write_text(TINY_BVH.replace("JOINT LeftLeg\n    {", "JOINT LeftLeg {").replace("End Site\n      {", "End Site {"))
    m = read_bvh(p, drop_rest_frame=False)
    assert m.skeleton.names == ("Hips", "LeftUpLeg", "LeftLeg")
    np.testing.assert_allclose(m.skeleton.tail[2], [0, -16.0, 0])


def test_rest_frame_detection(tmp_path):
    rng = np.random.default_rng(3)
    T = 6
    angles = np.cumsum(rng.normal(scale=2, size=(T, 2, 3)), axis=0) + 30
    local = Rotation.from_euler("ZXY", angles.reshape(-1, 3), degrees=True).as_matrix().reshape(T, 2, 3, 3)
    args = (["a", "b"], [-1, 0], np.zeros((2, 3)), {1: np.ones(3)}, ["ZXY", "ZXY"], np.zeros((T, 3)), local)
    with_rest = write_bvh(tmp_path / "r.bvh", *args, rest_frame=True)
    without = write_bvh(tmp_path / "n.bvh", *args, rest_frame=False)
    assert read_bvh(with_rest).n_frames == T
    assert read_bvh(without).n_frames == T


def test_broken_frames(tmp_path, caplog):
    text = TINY_BVH.replace("1.1 35.1 2.1 0.5", "1.1 nan 2.1 0.5")
    p = tmp_path / "b.bvh"
    p.write_text(text)
    m = read_bvh(p, drop_rest_frame=False)
    np.testing.assert_array_equal(m.broken, [1])
    np.testing.assert_array_equal(m.root[1], m.root[0])
    assert "broken" in caplog.text
    p.write_text(TINY_BVH.replace("1.1 35.1 2.1 0.5", "1.1 -1.#IND 2.1 0.5"))
    np.testing.assert_array_equal(read_bvh(p, drop_rest_frame=False).broken, [1])


@pytest.mark.parametrize("mutate,message,line", [
    (lambda t: t.replace("Frames: 3", "Frames: 2"), "frame count mismatch: header says 2 frames", 22),
    (lambda t: t.replace("1.1 35.1", "1.1 abc"), "not a number", 25),
    (lambda t: t.replace("1.1 35.1 2.1 ", "1.1 35.1 "), "expected 12 channel values, got 11", 25),
    (lambda t: t.replace("Xrotation Yrotation Zrotation", "Xrotation Yrotation Wrotation"), "unknown channel", 13),
    (lambda t: t.replace("CHANNELS 3 Zrotation", "CHANNELS 2 Zrotation"), "CHANNELS says 2 but lists 3", 9),
    (lambda t: t.replace("OFFSET 0 -17.0 0", "OFFSET 0 -17.0"), "OFFSET needs 3 numbers", 12),
    (lambda t: t.replace("HIERARCHY", "HIERARCH"), "starts with HIERARCHY", 1),
    (lambda t: t.replace("  }\n}\nMOTION", "  }\nMOTION"), "MOTION before the hierarchy is closed", 20),
    (lambda t: t.replace("Frame Time: 0.0083333", "Frame Time: 0"), "Frame Time must be positive", 23),
    (lambda t: t.replace("  JOINT LeftUpLeg\n  {\n", "  JOINT LeftUpLeg\n"), "expected '{' after JOINT LeftUpLeg", 7),
])
def test_errors_name_file_and_line(tmp_path, mutate, message, line):
    p = tmp_path / "e.bvh"
    text = mutate(TINY_BVH)
    assert text != TINY_BVH
    p.write_text(text)
    with pytest.raises(MocapError) as e:
        read_bvh(p)
    assert message in str(e.value)
    assert str(e.value).startswith(f"{p}:{line}: ")
