# More Bending (paper Fig 6: "far more constrained than Walking & Bending").
# The human crouches in front of a chair pushed against a wall, between a desk and a filing
# cabinet, and puts two tools deep under the chair seat: both hands pass between the front
# chair legs (41 cm apart) and below the seat (underside 42 cm above the floor) while the head
# and shoulders stay clear of the seat's rounded front edge.  A shelf bracket overhead limits
# standing up straight on the way down.  World: x forward (towards the chair), y left, z up.
name: more_bending
description: bend and stretch to put tools under a chair, between a desk, a cabinet and a wall
floor: {height: 0.0}
bounds: {lo: [-0.3, -0.2, 0.45], hi: [0.25, 0.2, 1.1]}
obstacles:
  - name: chair
    type: chair
    params: {seat_height: 0.46, seat: 0.5, thickness: 0.04, back_height: 0.45, leg_radius: 0.018, edge_radius: 0.015, detail: 8, sections: 48}
    pose: {translation: [0.62, 0.0, 0.0]}
  - name: wall
    type: box
    params: {size: [0.1, 2.4, 2.4]}
    pose: {translation: [0.95, 0.0, 1.2]}
  - name: desk
    type: table
    params: {length: 0.7, width: 1.0, height: 0.74, thickness: 0.03, edge_radius: 0.015, detail: 6, flat: 2}
    pose: {translation: [0.45, 0.85, 0.0], rotation: {z: 90}}
  - name: cabinet
    type: rounded_box
    params: {size: [0.6, 0.45, 1.1], radius: 0.015, detail: 5, flat: 3}
    pose: {translation: [0.55, -0.62, 0.55]}
  - name: bracket
    type: rounded_box
    params: {size: [0.35, 1.4, 0.04], radius: 0.015, detail: 5, flat: 3}
    pose: {translation: [0.82, 0.0, 1.6]}
held:
  - name: wrench
    body: rwrist
    mass: 0.5
    capsules:
      - {name: shaft, a: [0.0, -0.16, -0.03], b: [0.0, -0.16, 0.14], radius: 0.018}
  - name: pliers
    body: lwrist
    mass: 0.3
    capsules:
      - {name: jaws, a: [0.0, 0.16, -0.03], b: [0.0, 0.16, 0.12], radius: 0.02}
start:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: -0.0992}       # on the goal crouch's feet: stand's root sits 9.92 cm behind crouch's
# Goal: the foundation's crouch 20 cm back, the trunk bent further forward and both hands,
# with the tools, 4 cm in under the seat between the front legs (scenes/tools/author.py: IK of
# lhand/rhand to [0.41, +-0.13, 0.24] on the trunk's flexion and both arms, 128 seeded
# restarts, most clearance kept; kneeling was tried and cannot keep the CoM over knees and toes).
goal:
  posture: crouch
  support: [lfoot, rfoot]
  root: {x: -0.2}
  joints:
    lowerback: {rx: 52.5}
    upperback: {rx: -4.6}
    thorax: {rx: -13.8}
    lhumerus: {rx: 29.0, ry: -7.0, rz: 89.8}
    lradius: {rx: 29.2}
    rhumerus: {rx: 29.0, ry: 7.0, rz: -89.8}
    rradius: {rx: 29.2}
  targets:
    - {frame: lhand, position: [0.41, 0.13, 0.24]}
    - {frame: rhand, position: [0.41, -0.13, 0.24]}
task: {time_limit: 90, seed: 4}
