# Bandai Namco Research Motion Dataset 1 and 2 -> SMPL-22.
# BVH: 22 joints, centimetres, Y up, _L is the performer's left. The dataset has two spine joints
# (Spine, Chest) where SMPL has three: spine2 is taken halfway between them. Bone lengths do not
# matter here: the HumanML3D pipeline retargets every clip onto its reference skeleton.
name: bandai
scale: 0.01
up: y
joints:
  pelvis: Hips
  l_hip: UpperLeg_L
  r_hip: UpperLeg_R
  spine1: Spine
  l_knee: LowerLeg_L
  r_knee: LowerLeg_R
  spine2: {between: [Spine, Chest], t: 0.5}
  l_ankle: Foot_L
  r_ankle: Foot_R
  spine3: Chest
  l_foot: Toes_L
  r_foot: Toes_R
  neck: Neck
  l_collar: Shoulder_L
  r_collar: Shoulder_R
  head: Head
  l_shoulder: UpperArm_L
  r_shoulder: UpperArm_R
  l_elbow: LowerArm_L
  r_elbow: LowerArm_R
  l_wrist: Hand_L
  r_wrist: Hand_R
