"""DeepMimic reader against pybullet's own code: the frame layout against its pose
interpolator, the skeleton against its URDF, the forward kinematics against pybullet's."""
from __future__ import annotations

import json
import re
import sys

import numpy as np
import pytest
from mocap_helpers import tiny_deepmimic

from humo.errors import MocapError
from humo.mocap import deepmimic
from humo.mocap.deepmimic import read_deepmimic
from humo.model.rotations import matrix_to_quat


@pytest.fixture(scope="module")
def bullet():
    p = pytest.importorskip("pybullet")
    import pybullet_data
    from pybullet_utils import bullet_client

    client = bullet_client.BulletClient(connection_mode=p.DIRECT)
    client.setAdditionalSearchPath(pybullet_data.getDataPath())
    yield client
    client.disconnect()


def _walk(pybullet_motions):
    return pybullet_motions / "humanoid3d_walk.txt"


def _pose_interpolator():
    """pybullet's HumanoidPoseInterpolator, loaded from its file: the pybullet_envs package
    itself imports gym, which the interpolator does not need."""
    import importlib.util
    from pathlib import Path

    import pybullet_data

    f = Path(pybullet_data.__file__).parent.parent / "pybullet_envs" / "deep_mimic" / "env" / "humanoid_pose_interpolator.py"
    if not f.is_file():
        pytest.skip("pybullet_envs is not installed with pybullet")
    spec = importlib.util.spec_from_file_location("_hpi", f)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.HumanoidPoseInterpolator


def test_layout_matches_pybullets_pose_interpolator(pybullet_motions, bullet):
    HumanoidPoseInterpolator = _pose_interpolator()

    path = _walk(pybullet_motions)
    frames = json.loads(path.read_text())["Frames"]
    m = read_deepmimic(path)
    interp = HumanoidPoseInterpolator()
    for k in (0, 7, 20):
        interp.Slerp(0.0, frames[k], frames[k + 1], bullet)
        pose = np.array(interp.GetPose())  # base pos, base orn (xyzw), then joints in their order
        np.testing.assert_allclose(pose[:3], m.root[k], atol=1e-9)
        col = 3
        for name in ("root", "chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder",
                     "right_elbow", "left_hip", "left_knee", "left_ankle", "left_shoulder", "left_elbow"):
            R = m.local[k, m.skeleton.index(name)]
            if name.endswith(("knee", "elbow")):
                assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(pose[col], abs=1e-9)
                col += 1
            else:
                q = matrix_to_quat(R)              # (w, x, y, z), w >= 0
                xyzw = pose[col:col + 4] / np.linalg.norm(pose[col:col + 4])
                xyzw = xyzw * np.sign(xyzw[3]) if xyzw[3] != 0 else xyzw
                np.testing.assert_allclose(np.r_[q[1:], q[0]], xyzw, atol=1e-6)
                col += 4


def test_skeleton_matches_the_urdf(pybullet_motions):
    import pybullet_data

    text = open(f"{pybullet_data.getDataPath()}/humanoid/humanoid.urdf", encoding="latin-1").read()
    sk = deepmimic.skeleton()
    for j in re.finditer(r'<joint name="(\w+)" type="(\w+)"\s*>(.*?)</joint>', text, re.S):
        name, kind, body = j.groups()
        if name not in sk.names:
            continue
        xyz = re.search(r'<origin rpy = "0 0 0" xyz = "([^"]+)"', body).group(1)
        np.testing.assert_allclose(sk.offset[sk.index(name)], np.array(xyz.split(), float) * deepmimic.URDF_SCALE)
        assert (kind == "revolute") == bool(np.any(sk.hinge[sk.index(name)]))


def test_forward_kinematics_matches_pybullet(pybullet_motions, bullet):
    path = _walk(pybullet_motions)
    frames = json.loads(path.read_text())["Frames"]
    m = read_deepmimic(path)
    h = bullet.loadURDF("humanoid/humanoid.urdf", [0, 0.85, 0], globalScaling=deepmimic.URDF_SCALE,
                        useFixedBase=True, flags=bullet.URDF_MAINTAIN_LINK_ORDER)
    names = [bullet.getJointInfo(h, j)[1].decode() for j in range(bullet.getNumJoints(h))]
    R = m.world_rotations()
    P = m.world_positions(R)
    for k in (3, 30):
        fr = frames[k]
        bullet.resetBasePositionAndOrientation(h, fr[1:4], [fr[5], fr[6], fr[7], fr[4]])
        for j, name in enumerate(m.skeleton.names[1:], 1):
            col = deepmimic._JOINTS[j][3]
            if deepmimic._JOINTS[j][4] == "a":
                bullet.resetJointStateMultiDof(h, names.index(name), [fr[col]])
            else:
                bullet.resetJointStateMultiDof(h, names.index(name), [fr[col + 1], fr[col + 2], fr[col + 3], fr[col]])
        for j, name in enumerate(m.skeleton.names[1:], 1):
            ls = bullet.getLinkState(h, names.index(name), computeForwardKinematics=True)
            np.testing.assert_allclose(ls[4], P[k, j], atol=2e-6)
            Rb = np.array(bullet.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
            np.testing.assert_allclose(Rb, R[k, j], atol=2e-6)


def test_all_pybullet_clips_read(pybullet_motions):
    clips = deepmimic.pybullet_clips()
    assert len(clips) >= 10
    for c in clips:
        m = read_deepmimic(c)
        assert m.n_frames > 10 and 10 <= m.fps <= 120 and len(m.broken) == 0


def test_tiny_file_and_errors(tmp_path):
    p = tmp_path / "m.txt"
    p.write_text(tiny_deepmimic(4))
    assert deepmimic.looks_like_deepmimic(p)
    m = read_deepmimic(p)
    assert m.n_frames == 4 and m.fps == 30.0
    np.testing.assert_allclose(m.root[:, 0], [0, 0.01, 0.02, 0.03])
    doc = json.loads(p.read_text())
    doc["Frames"][2] = doc["Frames"][2][:40]
    p.write_text(json.dumps(doc, indent=0))
    with pytest.raises(MocapError, match=r"m.txt:\d+: frame 2 must be a list of 44 numbers"):
        read_deepmimic(p)
    p.write_text('{"Frames": [[1, 2}')
    with pytest.raises(MocapError, match="not valid JSON"):
        read_deepmimic(p)
    p.write_text('{"Loop": "wrap"}')
    with pytest.raises(MocapError, match="Frames"):
        read_deepmimic(p)
    doc = json.loads(tiny_deepmimic(3))
    doc["Frames"][1][8:12] = [0, 0, 0, 0]
    p.write_text(json.dumps(doc))
    np.testing.assert_array_equal(read_deepmimic(p).broken, [1])


def test_missing_pybullet_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pybullet_data", None)  # import now raises ImportError
    with pytest.raises(MocapError, match=r"pip install 'humo\[demo\]'"):
        deepmimic.pybullet_motions_dir()
