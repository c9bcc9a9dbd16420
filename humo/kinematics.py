"""Batched kinematics of the human model (the contract name; the code is in
:mod:`humo.model.kinematics`)."""
from humo.model.kinematics import (  # noqa: F401
    Pose,
    capsules,
    com,
    com_jacobian,
    contact_points,
    fk,
    frame_jacobian,
    frame_points,
    frame_rotation,
    point_jacobian,
    pose_soa,
)
