"""Inverse dynamics, CoM and ZMP (the contract name; the code is in :mod:`humo.model.dynamics`)."""
from humo.model.dynamics import (  # noqa: F401
    GRAVITY,
    InverseDynamics,
    build_pinocchio,
    from_pinocchio,
    inverse_dynamics,
    time_derivatives,
    to_pinocchio,
    zmp_from_wrench,
)
from humo.model.kinematics import com, dof_axes_soa  # noqa: F401
