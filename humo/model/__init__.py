"""The 38-DOF human: skeleton, kinematics, dynamics, rotations.

>>> from humo import model
>>> m = model.load()
>>> m.dof, len(m.components)
(38, 5)
"""
from humo.model.skeleton import DOF, HumanModel, default_model_path, load

__all__ = ["DOF", "HumanModel", "default_model_path", "load"]
