# Object Picking (paper Fig 3, Table 1: 4 obstacles, 7,967 triangles).
# The human crouches at a high work table whose near edge is rounded, its head just in front
# of the edge and its right arm deep under the table, a grate close behind it, a crate under
# the table in front of it and a duct hanging from the ceiling above where it stands up.  It
# holds a can in the right hand from the start (it has just picked it up from under the
# table) and ends standing, putting the can on the table.  The arm must come out from under
# the table top (blocked above, in front and by the crate), the head must clear the rounded
# edge while the grate keeps the hips from going back, and the duct keeps the head from
# rising above standing height.
# World: x forward (towards the table), y left, z up, metres.  Angles in degrees.
name: picking
description: knee-bent start under a round-edged table, grate behind, duct above; put the can on the table
floor: {height: 0.0}
bounds: {lo: [-0.45, -0.4, 0.45], hi: [0.45, 0.4, 1.1]}
obstacles:
  - name: table
    type: table
    params: {length: 1.2, width: 1.3, height: 1.11, thickness: 0.045, edge_radius: 0.0225, leg: 0.05, inset: 0.05, detail: 8, flat: 2}
    pose: {translation: [1.20, 0.0, 0.0]}
  - name: grate
    type: grate
    params: {width: 1.6, height: 1.3, bar_radius: 0.012, spacing: 0.1, sections: 20}
    pose: {translation: [-0.32, 0.0, 0.0]}
  - name: duct
    type: rounded_box
    params: {size: [0.6, 2.0, 0.3], radius: 0.08, detail: 5, flat: 2}
    pose: {translation: [-0.05, 0.0, 2.0]}
  - name: crate
    type: rounded_box
    params: {size: [0.4, 0.6, 0.45], radius: 0.02, detail: 3}
    pose: {translation: [1.32, 0.1, 0.225], rotation: {z: 10}}
held:
  - name: can
    body: rwrist
    mass: 0.4
    capsules:
      - {name: can, a: [0.0, -0.16, -0.05], b: [0.0, -0.16, 0.05], radius: 0.035}
# Start: the foundation's crouch, the head just in front of the rounded edge; the right arm
# reaches under the table, where it has just picked up the can (scenes/tools/author.py: IK of
# rhand to [0.70, -0.30, 0.35] on the right arm).
start:
  posture: crouch
  support: [lfoot, rfoot]
  joints:
    rhumerus: {rx: 59.2, ry: 1.7, rz: -66.8}
    rradius: {rx: -2.7}
# Goal: standing on the same feet, the can over the table 6 cm in from the rounded edge
# (author.py: IK of rhand to [0.64, -0.20, 1.21] on the right arm, then the root moved onto
# the start's feet).
goal:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: 0.1008}        # the crouch's feet: stand's root sits 10.08 cm further forward
  joints:
    rhumerus: {rx: 42.6, ry: 0.0, rz: -88.0}
    rradius: {rx: -2.3}
  targets:
    - {frame: rhand, position: [0.66, -0.2, 1.28]}
task: {time_limit: 60, seed: 1}
