# DeepMimic's humanoid (pybullet_data/humanoid/humanoid.urdf at scale 0.25): y up, x forward,
# z right; it rests with the arms hanging down.  It has one spine joint (chest, at about the
# height of humo's thorax joint), a neck that carries the head, ball hips, ankles and
# shoulders, hinge knees and elbows, and no wrists.  `rest: auto` turns humo's T-pose arms
# down onto DeepMimic's and aligns humo's elbow and knee hinges with DeepMimic's (z) hinges;
# the feet are flat in both rest poses, so they inherit the shank's compensation.
name: deepmimic
description: DeepMimic humanoid motions (pybullet's data/motions/humanoid3d_*.txt)
formats: [deepmimic]
axes: deepmimic
detect: [root, chest, neck, right_hip, right_knee, right_ankle, right_shoulder, right_elbow,
         left_hip, left_knee, left_ankle, left_shoulder, left_elbow]
bodies:
  root: {joint: root}
  lfemur: {joint: left_hip, to: left_knee}
  ltibia: {joint: left_knee, to: left_ankle}
  lfoot: {joint: left_ankle, rest: inherit}
  rfemur: {joint: right_hip, to: right_knee}
  rtibia: {joint: right_knee, to: right_ankle}
  rfoot: {joint: right_ankle, rest: inherit}
  thorax: {joint: chest, to: neck}
  lowerneck: {joint: neck, to: end}
  lhumerus: {joint: left_shoulder, to: left_elbow}
  lradius: {joint: left_elbow, to: end}
  rhumerus: {joint: right_shoulder, to: right_elbow}
  rradius: {joint: right_elbow, to: end}
