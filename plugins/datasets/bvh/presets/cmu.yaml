# CMU Graphics Lab Motion Capture Database, BVH conversion (31 joints: Hips, LHipJoint, LeftUpLeg,
# ..., LowerBack, Spine, Spine1, Neck, Neck1, Head, LeftShoulder, LeftArm, ...) -> SMPL-22.
# Units are the conversion's (about 5.6444 cm), Y up. The collar joints of SMPL sit between the
# CMU shoulder (clavicle root) and arm joints.
name: cmu
scale: 0.056444
up: y
joints:
  pelvis: Hips
  l_hip: LeftUpLeg
  r_hip: RightUpLeg
  spine1: Spine
  l_knee: LeftLeg
  r_knee: RightLeg
  spine2: {between: [Spine, Spine1], t: 0.5}
  l_ankle: LeftFoot
  r_ankle: RightFoot
  spine3: Spine1
  l_foot: LeftToeBase
  r_foot: RightToeBase
  neck: Neck1
  l_collar: {between: [LeftShoulder, LeftArm], t: 0.4}
  r_collar: {between: [RightShoulder, RightArm], t: 0.4}
  head: Head
  l_shoulder: LeftArm
  r_shoulder: RightArm
  l_elbow: LeftForeArm
  r_elbow: RightForeArm
  l_wrist: LeftHand
  r_wrist: RightHand
