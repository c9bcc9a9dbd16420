"""Trajectory refinement: search and mapping onto mocap, the blend criteria (CLR, PS, TV),
the motion blender (HMT-I) and replanning (HMT-II)."""
