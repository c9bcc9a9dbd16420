# Walking & Bending (paper Fig 5, Table 1: 7 obstacles, 372,609 triangles).
# The human walks along a passage between two walls, ducking under a pipe and a hanging sign
# at head height, then bends and reaches through the door opening of a car to put a tool on
# the seat.  The opening is 0.9 m wide and 0.75 m tall (sill 0.45 m, top 1.2 m): the arm and
# the tool must pass it while the head comes down to it, under the roof's edge.  A bollard
# and a tool cart flank the approach to the car.  World: x along the passage (towards the
# car), y left, z up, metres.
name: walk_bend
description: walk along a passage ducking under head-height obstacles, then put a tool into a car through its door
floor: {height: 0.0}
bounds: {lo: [-2.8, -0.25, 0.55], hi: [1.0, 0.25, 1.1]}
locomotion: walk
obstacles:
  - name: wall_left
    type: rounded_box
    params: {size: [3.6, 0.12, 2.2], radius: 0.02, detail: 4, flat: 8}
    pose: {translation: [-1.2, 0.62, 1.1]}
  - name: wall_right
    type: rounded_box
    params: {size: [3.6, 0.12, 2.2], radius: 0.02, detail: 4, flat: 8}
    pose: {translation: [-1.2, -0.62, 1.1]}
  - name: pipe
    type: cylinder
    params: {radius: 0.08, height: 1.4, axis: y, sections: 96}
    pose: {translation: [-1.7, 0.0, 1.66]}
  - name: sign
    type: rounded_box
    params: {size: [0.06, 0.7, 0.35], radius: 0.02, detail: 6, flat: 4}
    pose: {translation: [-0.7, 0.1, 1.77], rotation: {z: 8}}
  - name: car
    type: car
    params: {detail: 24, flat: 6}
    pose: {translation: [2.075, 0.3, 0.0], rotation: {z: -90}}
  - name: bollard
    type: cylinder
    params: {radius: 0.09, height: 0.9, sections: 128}
    pose: {translation: [1.0, -0.75, 0.45]}
  - name: cart
    type: rounded_box
    params: {size: [0.5, 0.4, 0.8], radius: 0.03, detail: 8, flat: 3}
    pose: {translation: [0.85, 0.85, 0.4], rotation: {z: 15}}
held:
  - name: tool
    body: rwrist
    mass: 0.8
    capsules:
      - {name: handle, a: [0.0, -0.16, -0.04], b: [0.0, -0.16, 0.08], radius: 0.022}
      - {name: head, a: [0.0, -0.16, 0.08], b: [0.0, -0.27, 0.08], radius: 0.03}
# Start: standing at the passage entrance, the tool in the right hand at the side.
start:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: -2.6, y: 0.0}
# Goal: bent over in front of the car, the head just outside the door plane (x = 1.2 m) and
# to the left of the arm, the right arm and the tool through the opening, the tool above the
# seat.  The feet are where the foundation's bend posture puts them 35 cm in front of the door
# plane.  Derived with scenes/tools/author.py (recipe walk_bend/goal: one IK of legs, torso,
# neck and right arm with the feet held and balance kept, rhand to [1.55, -0.05, 0.72], head
# to [1.05, 0.25, 0.80], 256 restarts near the bend posture, most clearance kept; the numbers
# below come from the IK as it was before its balance rows changed, 2026-12-13 - the tool now
# lands on another answer of the same recipe).  An earlier goal put the head and shoulders
# 25 cm through the opening; no plan was found for it (see the README, Planning).
goal:
  posture: bend
  support: [lfoot, rfoot]
  root: {x: 0.8291, y: -0.0225, z: auto, yaw: 14.8, pitch: 16.0, roll: -0.7}
  joints:
    lfemur: {rx: -27.6, ry: 24.3, rz: -28.8}
    ltibia: {rx: 7.1}
    lfoot: {rx: 2.7, rz: -40.7}
    rfemur: {rx: -18.4, ry: -35.8, rz: 36.1}
    rtibia: {rx: -9.5}
    rfoot: {rx: 6.5, rz: 23.8}
    lowerback: {rx: 43.2, ry: 37.2, rz: 6.3}
    upperback: {rx: 45.0}
    thorax: {rx: 29.9, ry: 10.0, rz: 30.0}
    lowerneck: {rx: 70.0, ry: 4.1, rz: 19.6}
    lhumerus: {rx: -32.6, ry: 22.8, rz: 69.1}
    lradius: {rx: 10.0}
    rhumerus: {rx: 103.5, ry: -87.8, rz: -102.8}
    rradius: {rx: 92.5}
    rwrist: {ry: -76.1}
  targets:
    - {frame: rhand, position: [1.55, -0.05, 0.72]}
task: {time_limit: 120, seed: 3}
