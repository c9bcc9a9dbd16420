# CMU BVH conversion with 3dsMax/Biped names (the "3dsMax-friendly" release): Hips,
# LHipJoint, LeftHip, LeftKnee, LeftAnkle, LeftToe, LowerBack, Chest, Chest2, Neck, Head,
# LeftCollar, LeftShoulder, LeftElbow, LeftWrist.  Names are shifted against CMU's: the
# joint LeftHip sits at the hip and turns the thigh (CMU lfemur), LeftKnee the shank, and so
# on.  Some variants of this conversion rest with the arms hanging down; `rest: auto` lifts
# them into humo's T-pose frame, the elbow hinges kept aligned.
name: 3dsmax
description: CMU BVH conversion with 3dsMax names (Hips, LHipJoint, LeftHip, LeftKnee, LeftAnkle, Chest, Chest2, ...)
formats: [bvh]
axes: cmu
detect: [Hips, LeftHip, LeftKnee, LeftAnkle, RightHip, RightKnee, RightAnkle, Chest, Chest2, Head,
         LeftShoulder, LeftElbow, LeftWrist, RightShoulder, RightElbow, RightWrist]
bodies:
  root: {joint: Hips}
  lfemur: {joint: LeftHip, to: LeftKnee}
  ltibia: {joint: LeftKnee, to: LeftAnkle}
  lfoot: {joint: LeftAnkle, to: [LeftToe, end]}
  rfemur: {joint: RightHip, to: RightKnee}
  rtibia: {joint: RightKnee, to: RightAnkle}
  rfoot: {joint: RightAnkle, to: [RightToe, end]}
  lowerback: {joint: [LowerBack, lowerback], to: Chest}
  upperback: {joint: Chest, to: Chest2}
  thorax: {joint: Chest2, rest: none}
  lowerneck: {joint: Head, from: [lowerneck, LowerNeck, Neck], to: Head.end, aim: true}
  lhumerus: {joint: LeftShoulder, to: LeftElbow}
  lradius: {joint: LeftElbow, to: LeftWrist}
  lwrist: {joint: LeftWrist, rest: inherit}
  rhumerus: {joint: RightShoulder, to: RightElbow}
  rradius: {joint: RightElbow, to: RightWrist}
  rwrist: {joint: RightWrist, rest: inherit}
