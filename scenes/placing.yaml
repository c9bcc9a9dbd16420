# Placing Object (paper Fig 4, Table 1: 5 obstacles, 52,810 triangles).
# The human has just picked a book from the table in front of it and must turn around
# (~180 degrees) to put it into a bookshelf compartment behind it.  A grate on its left, a
# floor lamp whose shade hangs at shoulder height behind its right, and a bin by its right
# foot leave little room for the arm and the book while the body turns; the compartment is
# 0.42 m tall and 0.3 m deep.  The feet step round on the spot (locomotion: walk, the root
# travels a few centimetres).  World: x forward at the start, y left, z up, metres.
name: placing
description: holding a book, turn backwards and put it on a bookshelf, among a grate and a lamp
floor: {height: 0.0}
bounds: {lo: [-0.3, -0.25, 0.6], hi: [0.2, 0.25, 1.1]}
locomotion: walk
obstacles:
  - name: table
    type: table
    params: {length: 0.8, width: 1.2, height: 0.75, thickness: 0.04, edge_radius: 0.015, detail: 8, flat: 2}
    pose: {translation: [0.72, 0.0, 0.0]}
  - name: bookshelf
    type: shelf
    params: {width: 0.9, depth: 0.3, height: 1.8, boards: 5, board: 0.02, edge_radius: 0.008, detail: 11}
    pose: {translation: [-0.68, -0.1, 0.0], rotation: {z: 180}}
  - name: grate
    type: grate
    params: {width: 1.3, height: 1.4, bar_radius: 0.012, spacing: 0.1, sections: 32}
    pose: {translation: [-0.1, 0.62, 0.0], rotation: {z: 90}}
  - name: lamp
    type: lamp
    params: {height: 1.65, base_radius: 0.16, pole_radius: 0.015, shade_bottom: 0.2, shade_top: 0.12, shade_height: 0.25, sections: 512}
    pose: {translation: [-0.45, -0.72, 0.0]}
  - name: bin
    type: cylinder
    params: {radius: 0.14, height: 0.45, sections: 128}
    pose: {translation: [0.15, -0.52, 0.225]}
held:
  - name: book
    body: rwrist
    mass: 0.9
    capsules:
      - {name: spine, a: [-0.09, -0.15, -0.03], b: [0.09, -0.15, -0.03], radius: 0.025}
      - {name: edge, a: [-0.09, -0.24, -0.03], b: [0.09, -0.24, -0.03], radius: 0.025}
# Start: standing at the table, the book lifted 9 cm above its top (scenes/tools/author.py:
# IK of rhand to [0.45, -0.15, 0.88] on the right arm).
start:
  posture: stand
  support: [lfoot, rfoot]
  joints:
    rhumerus: {rx: 0.2, ry: 9.5, rz: -90.0}
    rradius: {rx: 4.2}
# Goal: turned round (yaw 180) 5 cm back, the book 9 cm deep in the compartment between the
# boards at 1.35 m and 1.78 m (author.py: IK of rhand to [-0.62, 0.10, 1.47] on the right
# arm, 64 seeded restarts, most clearance kept).
goal:
  posture: stand
  support: [lfoot, rfoot]
  root: {x: -0.05, y: 0.0, yaw: 180}
  joints:
    rhumerus: {rx: 60.0, ry: 28.1, rz: -45.1}
    rradius: {rx: 26.5}
    rwrist: {ry: -161.0}
  targets:
    - {frame: rhand, position: [-0.62, 0.1, 1.47]}
task: {time_limit: 60, seed: 2}
