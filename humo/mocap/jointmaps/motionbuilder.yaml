# CMU BVH conversion with MotionBuilder names (the "MotionBuilder-friendly" release).  Its
# hierarchy is CMU's bone for bone (LHipJoint = lhipjoint, LeftUpLeg = lfemur, LeftLeg =
# ltibia, LeftFoot = lfoot, LeftToeBase = ltoes, LowerBack, Spine = upperback, Spine1 =
# thorax, Neck/Neck1/Head = lowerneck/upperneck/head, LeftShoulder = lclavicle, LeftArm =
# lhumerus, LeftForeArm = lradius, LeftHand = lwrist), so the folding is as for ASF/AMC.
# A BVH joint sits where its ASF bone starts; its rotation moves the segment to its child.
name: motionbuilder
description: CMU BVH conversion with MotionBuilder names (Hips, LHipJoint, LeftUpLeg, LeftLeg, Spine, ...)
formats: [bvh]
axes: cmu
detect: [Hips, LeftUpLeg, LeftLeg, LeftFoot, RightUpLeg, RightLeg, RightFoot, Spine, Spine1, Head,
         LeftArm, LeftForeArm, LeftHand, RightArm, RightForeArm, RightHand]
bodies:
  root: {joint: Hips}
  lfemur: {joint: LeftUpLeg, to: LeftLeg}
  ltibia: {joint: LeftLeg, to: LeftFoot}
  lfoot: {joint: LeftFoot, to: end}
  rfemur: {joint: RightUpLeg, to: RightLeg}
  rtibia: {joint: RightLeg, to: RightFoot}
  rfoot: {joint: RightFoot, to: end}
  lowerback: {joint: [LowerBack, Spine], to: [Spine, Spine1]}
  upperback: {joint: Spine, to: Spine1}
  thorax: {joint: Spine1, to: [Neck, end]}
  lowerneck: {joint: Head, from: [Neck, Head], to: Head.end, aim: true}
  lhumerus: {joint: LeftArm, to: LeftForeArm}
  lradius: {joint: LeftForeArm, to: LeftHand}
  lwrist: {joint: LeftHand, to: end}
  rhumerus: {joint: RightArm, to: RightForeArm}
  rradius: {joint: RightForeArm, to: RightHand}
  rwrist: {joint: RightHand, to: end}
