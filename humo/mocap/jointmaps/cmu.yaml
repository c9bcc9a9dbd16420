# CMU's own ASF/AMC bone names.  humo's joints ARE CMU's (same rest directions and axes, see
# configs/human38.yaml), so every body follows the CMU bone of the same name; the dropped
# DOFs fold into the kept ones by composition:
#   lhipjoint/rhipjoint (no dofs)   rigid with the pelvis
#   upperback ry, rz                 into thorax (thorax follows CMU thorax exactly)
#   upperneck, head                  lowerneck spans CMU's neck-and-head chain: its bone lies along
#                                    the chain (lowerneck start -> head end), its twist is the head's
#   lclavicle/rclavicle              into the humerus (its orientation is CMU's humerus)
#   lhand, lfingers, lthumb, toes    the hand is rigid with lwrist, the toes with the foot
# `rest: auto` turns humo's rest bone direction onto the subject's own ASF direction (a few
# degrees for subjects other than 02), keeping the hinges (knee, elbow) aligned.
name: cmu
description: CMU ASF/AMC bone names (the original CMU format)
formats: [asf]
axes: cmu
detect: [root, lfemur, ltibia, lfoot, rfemur, rtibia, rfoot, lowerback, upperback, thorax,
         lowerneck, head, lhumerus, lradius, lwrist, rhumerus, rradius, rwrist]
bodies:
  root: {joint: root}
  lfemur: {joint: lfemur, to: end}
  ltibia: {joint: ltibia, to: end}
  lfoot: {joint: lfoot, to: end}
  rfemur: {joint: rfemur, to: end}
  rtibia: {joint: rtibia, to: end}
  rfoot: {joint: rfoot, to: end}
  lowerback: {joint: lowerback, to: end}
  upperback: {joint: upperback, to: end}
  thorax: {joint: thorax, to: end}
  lowerneck: {joint: head, from: lowerneck, to: head.end, aim: true}
  lhumerus: {joint: lhumerus, to: end}
  lradius: {joint: lradius, to: end}
  lwrist: {joint: lwrist, to: end}
  rhumerus: {joint: rhumerus, to: end}
  rradius: {joint: rradius, to: end}
  rwrist: {joint: rwrist, to: end}
report:
  # segments humo does not have, compared with the body that carries them
  lhand: {body: lwrist, from: lhand, to: end}
  rhand: {body: rwrist, from: rhand, to: end}
  head: {body: lowerneck, from: head, to: end}
