# The UR5 of ur5.urdf (beside this file) with collision capsules, one or two per link.
#
# Source of the sizes: the collision capsules of MuJoCo Menagerie's UR5e model
# (google-deepmind/mujoco_menagerie, universal_robots_ur5e/ur5e.xml; Apache-2.0), whose body
# frames are ur_description's link frames, as here. Radii as published there (shoulder and
# elbow housings 0.06 and 0.055 m, upper-arm tube 0.05 m, forearm tube 0.038 m, wrists
# 0.04 m); the segments keep their ends on the same joint axes and link lines, moved to the
# UR5's (CB3) offsets where the UR5e's differ: shoulder height 0.0892 (UR5e 0.163), shoulder
# offset 0.136 (0.138), elbow offset 0.120 (0.131), wrist offsets 0.093 and 0.0947 (0.127 and
# 0.1), flange 0.0823 (0.1). The UR5e's wrist-3 cylinder is kept a cylinder.
name: ur5_capsules
urdf: ur5.urdf
tool: tool0
params: {g: 9.81}
collision:
  source: MuJoCo Menagerie ur5e.xml collision capsules, moved to the UR5's offsets
  shapes:
    - {link: shoulder_link, capsule: {from: [0, 0, -0.06], to: [0, 0, 0.02], radius: 0.06}}
    - {link: upper_arm_link, capsule: {from: [0, -0.10, 0], to: [0, 0.02, 0], radius: 0.06}}
    - {link: upper_arm_link, capsule: {from: [0, 0, 0], to: [0, 0, 0.40], radius: 0.05}}
    - {link: forearm_link, capsule: {from: [0, 0.02, 0], to: [0, 0.12, 0], radius: 0.055}}
    - {link: forearm_link, capsule: {from: [0, 0, 0.01], to: [0, 0, 0.38], radius: 0.038}}
    - {link: wrist_1_link, capsule: {from: [0, -0.02, 0], to: [0, 0.085, 0], radius: 0.04}}
    - {link: wrist_2_link, capsule: {from: [0, 0, -0.02], to: [0, 0, 0.09], radius: 0.04}}
    - {link: wrist_3_link, cylinder: {from: [0, 0.0423, 0], to: [0, 0.0823, 0], radius: 0.04}}
