"""humo: human motion in constrained environments.

A batch tool that turns a scene (obstacles, a start and a goal posture) into a collision-free,
balanced, natural-looking motion of a 38-DOF human, after Pan, Zhang, Lin and Manocha,
"A Hybrid Approach for Simulating Human Motion in Constrained Environments".
"""
__version__ = "0.1.0"
