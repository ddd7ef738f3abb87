# The SMPL-22 skeleton used by HumanML3D (Guo et al., CVPR 2022), as data.
name: smpl22
title: SMPL-22  # how messages name it
joints: [pelvis, l_hip, r_hip, spine1, l_knee, r_knee, spine2, l_ankle, r_ankle, spine3, l_foot,
         r_foot, neck, l_collar, r_collar, head, l_shoulder, r_shoulder, l_elbow, r_elbow, l_wrist,
         r_wrist]
parents: [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
# HumanML3D's kinematic chain (paramUtil.t2m_kinematic_chain): IK and FK walk these in order.
kinematic_chain: [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21],
                  [9, 13, 16, 18, 20]]
# Rest-pose bone directions (paramUtil.t2m_raw_offsets); the person faces +Z, left is +X.
raw_offsets: [[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0],
              [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0],
              [-1, 0, 0], [0, 0, 1], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0],
              [0, -1, 0]]
# Bone lengths (metres) of HumanML3D's reference skeleton (clip 000021), to which every clip is
# retargeted ("uniform skeleton"); read off the published new_joints, where they are constant.
reference_bone_lengths: [0.0, 0.103074, 0.109883, 0.131568, 0.393623, 0.390188, 0.14319,
                         0.432433, 0.425643, 0.057365, 0.143382, 0.149419, 0.21936, 0.137487,
                         0.143383, 0.103039, 0.131614, 0.122984, 0.25684, 0.263092, 0.266012,
                         0.269876]
face_joints: [2, 1, 17, 16]   # r_hip, l_hip, r_shoulder, l_shoulder
feet: {left: [7, 10], right: [8, 11]}
leg_joints: [5, 8]            # the uniform-skeleton scale is the ratio of these bone lengths
# The effort regions (and, in order, the VAE's latent groups).
effort_grouping: smpl22_regions
groupings:
  smpl22_regions:
    doc: "Seven disjoint effort regions aligned with the seven latent groups (default)"
    groups:
      root: [0]
      left_lower: [1, 4, 7, 10]
      right_lower: [2, 5, 8, 11]
      spine: [3, 6, 9]
      left_upper: [13, 16, 18, 20]
      right_upper: [14, 17, 19, 21]
      head: [12, 15]
  salad_effective:
    doc: "SALAD's overlapping level-2 pooling sets (each latent group's receptive joints)"
    groups:
      root: [0, 1, 2, 3, 4, 5, 6, 9]
      left_lower: [0, 1, 2, 3, 4, 7, 10]
      right_lower: [0, 1, 2, 3, 5, 8, 11]
      spine: [0, 1, 2, 3, 6, 9, 12, 13, 14]
      left_upper: [6, 9, 12, 13, 14, 16, 18, 20]
      right_upper: [6, 9, 12, 13, 14, 17, 19, 21]
      head: [6, 9, 12, 13, 14, 15]
# Skeleton-aware VAE pooling (SALAD-style, 22 -> 12 -> 7): level1 lists joints per node, level2
# lists level-1 nodes per latent group; the 7 groups follow smpl22_regions' order, so latent
# group g and effort region g cover the same body part.
vae_pooling:
  level1: [[0], [1, 4], [7, 10], [2, 5], [8, 11], [3, 6], [9], [12, 15], [13, 16], [18, 20], [14, 17], [19, 21]]
  level2: [[0], [1, 2], [3, 4], [5, 6], [8, 9], [10, 11], [7]]
