# An easy reach (not a paper benchmark; issue 14): standing in front of an open shelf unit,
# the person reaches with the right hand into the compartment at chest height.  The space is
# open: nothing is behind or beside the person, the hand only has to enter between two boards.
# It keeps measured where a whole-body search beats decomposing (benchmarks/bench_ompl.py,
# benchmarks/bench_plan.py --scenes reach_shelf).
# World: x forward (towards the shelf), y left, z up, metres.  Angles in degrees.
name: reach_shelf
description: stand in front of an open shelf and reach into the chest-height compartment
floor: {height: 0.0}
bounds: {lo: [-0.3, -0.3, 0.6], hi: [0.3, 0.3, 1.1]}
obstacles:
  - name: shelf
    type: shelf
    params: {width: 0.9, depth: 0.35, height: 1.8, boards: 5, board: 0.02, edge_radius: 0.008, detail: 5}
    pose: {translation: [0.62, 0.0, 0.0]}
start:
  posture: stand
  support: [lfoot, rfoot]
goal:
  posture: stand
  support: [lfoot, rfoot]
  targets:
    - {frame: rhand, position: [0.55, -0.15, 1.1]}
task: {time_limit: 60, seed: 0}
