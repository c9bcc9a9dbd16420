"""Motion capture: readers (CMU ASF/AMC, BVH, DeepMimic), retargeting onto humo's 38-DOF
model, and the posture database.

>>> from humo import model, mocap
>>> m = model.load()
>>> db = mocap.load_database("../shared/cmu", m)          # doctest: +SKIP
>>> db.postures["A4"].shape                               # doctest: +SKIP
(943, 38)
"""
from humo.mocap.asfamc import read_amc, read_asf
from humo.mocap.bvh import read_bvh
from humo.mocap.database import DEFAULT_THRESHOLD, Clip, PostureDB, build
from humo.mocap.deepmimic import read_deepmimic
from humo.mocap.library import cache_dir, discover, index, load_database, read_motion
from humo.mocap.jointmap import JointMap, load_joint_map
from humo.mocap.retarget import Retargeted, retarget, segment_errors
from humo.mocap.source import Motion, Skeleton

__all__ = [
    "DEFAULT_THRESHOLD", "Clip", "JointMap", "Motion", "PostureDB", "Retargeted", "Skeleton", "build",
    "cache_dir", "discover", "index", "load_database", "load_joint_map", "read_amc", "read_asf", "read_bvh",
    "read_deepmimic", "read_motion", "retarget", "segment_errors",
]
