"""What every stage shares about motion: the path and its parameter (:mod:`path`), the travel
metric (:mod:`metric`), support polygons and CoM margins (:mod:`balance`) and the batched IK
that holds contacts, balances and reaches (:mod:`ik`).  The planner and the blend stages both
build on this layer; neither imports the other."""
