"""Test helpers: tiny synthetic ASF/AMC/BVH/DeepMimic files, and a BVH writer that converts
an ASF/AMC take into another naming and rest pose (the way CMU's BVH conversions were made),
with scipy as the independent Euler-angle reference."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

TINY_ASF = """# tiny skeleton for tests
:version 1.10
:name tiny
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  a thigh, a shank and a foot
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0.34202 -0.939693 0
     length 7.5
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name ltibia
     direction 0.34202 -0.939693 0
     length 7.2
     axis 0 0 20 XYZ
    dof rx
    limits (-10.0 170.0)
  end
  begin
     id 3
     name lfoot
     direction 0.0886837 -0.243657 0.965798
     length 2.2
     axis -90 0 20 XYZ
    dof rx rz
    limits (-45.0 90.0)
           (-70.0 20.0)
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
    ltibia lfoot
  end
"""


def tiny_amc(frames: int = 3) -> str:
    lines = [":FULLY-SPECIFIED", ":DEGREES"]
    for f in range(1, frames + 1):
        lines += [str(f), f"root 1.0 {16.0 + 0.1 * f} -2.0 {f * 1.5} -3.0 2.0", f"lfemur {-10.0 - f} 2.5 -1.0",
                  f"ltibia {20.0 + f}", "lfoot -5.0 3.0"]
    return "\n".join(lines) + "\n"


TINY_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 3.0 -1.0 0.5
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLeg
    {
      OFFSET 0 -17.0 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 -16.0 0
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0083333
1.0 35.0 2.0 0.0 1.0 2.0 10.0 -5.0 3.0 20.0 0.0 1.0
1.1 35.1 2.1 0.5 1.5 2.5 11.0 -5.5 3.5 21.0 0.5 1.5
1.2 35.2 2.2 1.0 2.0 3.0 12.0 -6.0 4.0 22.0 1.0 2.0
"""


def tiny_deepmimic(frames: int = 3) -> str:
    rows = []
    for f in range(frames):
        row = [0.0333, 0.01 * f, 0.85, 0.0, 1.0, 0.0, 0.0, 0.0]
        for _ in range(2):  # chest, neck
            row += [1.0, 0.0, 0.0, 0.0]
        for _ in range(2):  # right then left: hip q, knee, ankle q, shoulder q, elbow
            row += [1.0, 0.0, 0.0, 0.0, -0.2, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.3]
        rows.append(row)
    rows[-1][0] = 0.0
    return json.dumps({"Loop": "none", "Frames": rows})


def euler_for_channels(R: np.ndarray, order: str) -> np.ndarray:
    """Angles [deg] (T, 3) of intrinsic rotations in ``order`` ("ZXY": Rz Rx Ry) giving R."""
    return Rotation.from_matrix(R).as_euler(order.upper(), degrees=True)


def write_bvh(path: Path, names, parent, offsets, end_sites, orders, root_pos, local, frame_time=1 / 120,
              rest_frame: bool = False) -> Path:
    """Write a BVH: joints (topological), OFFSETs, End Sites {joint: offset}, per-joint rotation
    channel order (e.g. "ZXY"), root positions (T, 3), local rotations (T, J, 3, 3)."""
    J = len(names)
    children = {j: [k for k in range(J) if parent[k] == j] for j in range(J)}
    out = ["HIERARCHY"]
    axis_name = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}

    emitted = []  # channel columns follow the order joints appear in the file

    def emit(j, depth):
        emitted.append(j)
        pad = "  " * depth
        out.append(f"{pad}{'ROOT' if parent[j] < 0 else 'JOINT'} {names[j]}")
        out.append(f"{pad}{{")
        out.append(f"{pad}  OFFSET {' '.join(f'{v:.6f}' for v in offsets[j])}")
        rot = " ".join(axis_name[c] for c in orders[j])
        if parent[j] < 0:
            out.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rot}")
        else:
            out.append(f"{pad}  CHANNELS 3 {rot}")
        for c in children[j]:
            emit(c, depth + 1)
        if not children[j]:
            e = end_sites.get(j, np.zeros(3))
            out.append(f"{pad}  End Site")
            out.append(f"{pad}  {{")
            out.append(f"{pad}    OFFSET {' '.join(f'{v:.6f}' for v in e)}")
            out.append(f"{pad}  }}")
        out.append(f"{pad}}}")

    emit(0, 0)
    cols = [root_pos]
    for j in emitted:
        cols.append(euler_for_channels(local[:, j], orders[j]))
    data = np.concatenate(cols, axis=1)
    if rest_frame:
        rest = np.zeros((1, data.shape[1]))
        rest[0, :3] = root_pos[0]
        data = np.concatenate([rest, data])
    out += ["MOTION", f"Frames: {len(data)}", f"Frame Time: {frame_time:.8f}"]
    out += [" ".join(f"{v:.6f}" for v in row) for row in data]
    path.write_text("\n".join(out) + "\n")
    return path


# Names of CMU's ASF bones in the MotionBuilder and 3dsMax BVH conversions.
MOTIONBUILDER = {
    "root": "Hips", "lhipjoint": "LHipJoint", "lfemur": "LeftUpLeg", "ltibia": "LeftLeg", "lfoot": "LeftFoot",
    "ltoes": "LeftToeBase", "rhipjoint": "RHipJoint", "rfemur": "RightUpLeg", "rtibia": "RightLeg",
    "rfoot": "RightFoot", "rtoes": "RightToeBase", "lowerback": "LowerBack", "upperback": "Spine",
    "thorax": "Spine1", "lowerneck": "Neck", "upperneck": "Neck1", "head": "Head", "lclavicle": "LeftShoulder",
    "lhumerus": "LeftArm", "lradius": "LeftForeArm", "lwrist": "LeftHand", "lhand": "LeftFingerBase",
    "lfingers": "LeftHandIndex1", "lthumb": "LThumb", "rclavicle": "RightShoulder", "rhumerus": "RightArm",
    "rradius": "RightForeArm", "rwrist": "RightHand", "rhand": "RightFingerBase", "rfingers": "RightHandIndex1",
    "rthumb": "RThumb",
}
MAX3DS = {
    "root": "Hips", "lhipjoint": "LHipJoint", "lfemur": "LeftHip", "ltibia": "LeftKnee", "lfoot": "LeftAnkle",
    "ltoes": "LeftToe", "rhipjoint": "RHipJoint", "rfemur": "RightHip", "rtibia": "RightKnee",
    "rfoot": "RightAnkle", "rtoes": "RightToe", "lowerback": "LowerBack", "upperback": "Chest",
    "thorax": "Chest2", "lowerneck": "Neck", "upperneck": "Neck1", "head": "Head", "lclavicle": "LeftCollar",
    "lhumerus": "LeftShoulder", "lradius": "LeftElbow", "lwrist": "LeftWrist", "lhand": "lhand",
    "lfingers": "LFingers", "lthumb": "LThumb", "rclavicle": "RightCollar", "rhumerus": "RightShoulder",
    "rradius": "RightElbow", "rwrist": "RightWrist", "rhand": "rhand", "rfingers": "RFingers", "rthumb": "RThumb",
}
ARM_BONES = ("humerus", "radius", "wrist", "hand", "fingers", "thumb")


def convert_amc_to_bvh(motion, path: Path, naming: dict, *, arms_down: bool = False, rng=None,
                       rest_frame: bool = False) -> Path:
    """Write an ASF/AMC ``motion`` as a BVH with ``naming``; ``arms_down`` rests the arms
    hanging (their rest frames turned 90 degrees about the forward axis); ``rng`` draws a random
    rotation channel order per joint (else ZXY)."""
    sk = motion.skeleton
    J = sk.n_joints
    O = np.broadcast_to(np.eye(3), (J, 3, 3)).copy()
    if arms_down:
        for j, n in enumerate(sk.names):
            if n[1:] in ARM_BONES:  # CMU axes: the forward axis is z; left arm +x -> down
                O[j] = Rotation.from_euler("z", -90 if n[0] == "l" else 90, degrees=True).as_matrix()
    tail = np.einsum("jik,jk->ji", O, sk.tail)
    offsets = np.zeros((J, 3))
    for j in range(1, J):
        offsets[j] = tail[sk.parent[j]]
    local = np.empty_like(motion.local)
    local[:, 0] = motion.local[:, 0]
    for j in range(1, J):
        p = sk.parent[j]
        local[:, j] = O[p] @ motion.local[:, j] @ O[j].T
    perms = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
    orders = [perms[rng.integers(6)] if rng is not None else "ZXY" for _ in range(J)]
    ends = {j: tail[j] for j in range(J)}
    names = [naming[n] for n in sk.names]
    return write_bvh(path, names, sk.parent, offsets, ends, orders, motion.root, local, 1 / motion.fps, rest_frame)
