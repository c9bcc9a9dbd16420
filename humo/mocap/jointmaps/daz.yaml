# The widely used BVH conversion of the CMU database with Daz/Poser names (B. Hahne's
# "Daz-friendly" release; what ../shared/cmu-bvh holds).  Its rest skeleton is one generic
# figure for every subject, not the subject's ASF: legs straight down (the ASF's are 20
# degrees apart), knees set back, the hand joint forward of the ASF wrist, a five-joint spine
# and neck (hip, abdomen, chest, neck, head) for CMU's seven.  Mapping: abdomen carries CMU's
# lowerback + upperback, chest CMU's thorax, head the neck-and-head; humo's upperback has no
# counterpart and stays straight.
#
# Rest compensation.  The conversion moves each joint frame like the ASF bone frame it came
# from, times a constant rotation: the difference of the two rest skeletons.  These `rest`
# angles (Z-Y-X degrees, humo axes) are that constant, measured once on take 02_01 (ASF/AMC
# vs this BVH, frames 3 on; humo.mocap.calibrate.fit_rest; a test re-measures them) and
# checked on take 02_02.  humo's lowerneck stands for the neck and the head, as in the CMU map,
# where it is aimed along the chord from the base of the neck to the top of the head; here the
# head's first child is an eye, so the head's end is given as `tip` in the head's frame
# (fitted once on take 02_01 so the chord follows the ASF's lowerneck -> head.end chord: 2.0
# deg mean, 1.8 on 02_02; the neck bone alone is 26-27 deg off it).  With `rest: auto` instead (geometry only: humo's rest bones turned
# onto this skeleton's), the femur lies ~8 deg forward and the forearm ~20 deg off (the hand
# joint sits forward of the wrist): see docs/readme/mocap.md.
name: daz
description: CMU BVH conversion with Daz/Poser names (hip, abdomen, chest, lShldr, lThigh, ...)
formats: [bvh]
axes: cmu
detect: [hip, abdomen, chest, neck, head, lShldr, lForeArm, lHand, rShldr, rForeArm, rHand,
         lThigh, lShin, lFoot, rThigh, rShin, rFoot]
bodies:
  root: {joint: hip, rest: [0.0, 0.0, 0.0]}
  lfemur: {joint: lThigh, to: lShin, rest: [-0.06, 6.24, -20.56]}
  ltibia: {joint: lShin, to: lFoot, rest: [-0.30, 5.98, -20.63]}
  lfoot: {joint: lFoot, to: end, rest: [-0.34, 0.09, -20.99]}
  rfemur: {joint: rThigh, to: rShin, rest: [0.14, 7.01, 20.37]}
  rtibia: {joint: rShin, to: rFoot, rest: [0.27, 6.20, 20.39]}
  rfoot: {joint: rFoot, to: end, rest: [0.44, 2.57, 20.77]}
  lowerback: {joint: abdomen, to: chest, rest: [0.52, -2.59, -1.67]}
  thorax: {joint: chest, to: neck, rest: [0.00, -0.30, -0.18]}
  lowerneck: {joint: head, from: neck, to: head.end, tip: [0.86, 8.25, -0.98], rest: [0.01, 14.05, 0.93], aim: true}
  lhumerus: {joint: lShldr, to: lForeArm, rest: [-0.10, 0.10, -8.02]}
  lradius: {joint: lForeArm, to: lHand, rest: [-0.17, 0.24, -8.09]}
  lwrist: {joint: lHand, rest: [-0.27, 0.23, -8.15]}
  rhumerus: {joint: rShldr, to: rForeArm, rest: [0.27, 0.03, 7.74]}
  rradius: {joint: rForeArm, to: rHand, rest: [0.28, 0.06, 7.77]}
  rwrist: {joint: rHand, rest: [0.25, 0.04, 7.76]}
