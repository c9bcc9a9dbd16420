# An easy reach into a car (not a paper benchmark; issue 14): standing before the open front
# door of the Walk & Bend car, the person reaches with the right hand through the opening to
# just above the seat.  Nothing is behind the person; only the door frame and the roof's edge
# constrain the arm and the head.  With scenes/extra/reach_shelf.yaml it keeps measured where a
# whole-body search beats decomposing (benchmarks/bench_ompl.py).
# World: x forward (towards the car), y left, z up, metres.  Angles in degrees.
name: reach_car
description: stand before a car's open door and reach inside, above the seat
floor: {height: 0.0}
bounds: {lo: [0.3, -0.3, 0.6], hi: [0.9, 0.3, 1.1]}
obstacles:
  - name: car
    type: car
    params: {detail: 24, flat: 6}
    pose: {translation: [2.075, 0.3, 0.0], rotation: {z: -90}}
start:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: 0.7, y: 0.0}
goal:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: 0.7, y: 0.0}
  targets:
    - {frame: rhand, position: [1.45,-0.05,0.8]}
task: {time_limit: 60, seed: 0}
