"""Planning: the decomposition planner, RRT-Connect, balance."""
