# The Panda of panda.urdf (beside this file) with Franka's own self-collision capsules.
#
# Source of the sizes: franka_description (frankaemika/franka_ros, Apache-2.0),
# robots/common/franka_arm.xacro and franka_hand.xacro, the `self_collision_geometries` of each
# link (the coarse capsules of the real robot's internal self-collision check), at
# safety_distance 0: each `collision_capsule xyz direction radius length` is written here as the
# segment of that length through xyz along that direction (length: between the spheres'
# centres, as the xacro says). link7's geometries sit in a frame turned by pi/4 about z
# (its `_sc` link): its second capsule's centre and axis are turned here. The hand's are in
# panda_hand's frame.
#
# Left out of self-collision beside adjacent links: (link5, link7), filtered by Drake's model
# of the same arm (RobotLocomotion/drake, manipulation/models/franka_description/README.md);
# link5's wrist capsule reaches link7's across link6.
name: panda_capsules
urdf: panda.urdf
tool: panda_hand
params: {g: 9.81}
collision:
  source: franka_description self_collision_geometries (franka_arm.xacro, franka_hand.xacro)
  shapes:
    - {link: panda_link0, capsule: {from: [-0.09, 0, 0.06], to: [-0.06, 0, 0.06], radius: 0.06}}
    - {link: panda_link1, capsule: {from: [0, 0, -0.333], to: [0, 0, -0.05], radius: 0.06}}
    - {link: panda_link2, capsule: {from: [0, 0, -0.06], to: [0, 0, 0.06], radius: 0.06}}
    - {link: panda_link3, capsule: {from: [0, 0, -0.22], to: [0, 0, -0.07], radius: 0.06}}
    - {link: panda_link4, capsule: {from: [0, 0, -0.06], to: [0, 0, 0.06], radius: 0.06}}
    - {link: panda_link5, capsule: {from: [0, 0, -0.31], to: [0, 0, -0.21], radius: 0.06}}
    - {link: panda_link5, capsule: {from: [0, 0.08, -0.20], to: [0, 0.08, -0.06], radius: 0.025}}
    - {link: panda_link6, capsule: {from: [0, 0, -0.07], to: [0, 0, 0.01], radius: 0.05}}
    - {link: panda_link7, capsule: {from: [0, 0, -0.06], to: [0, 0, 0.08], radius: 0.04}}
    - {link: panda_link7, capsule: {from: [0.038891, 0.038891, 0.082], to: [0.045962, 0.045962, 0.082], radius: 0.03}}
    - {link: panda_hand, capsule: {from: [0, -0.05, 0.04], to: [0, 0.05, 0.04], radius: 0.04}}
    - {link: panda_hand, capsule: {from: [0, -0.05, 0.10], to: [0, 0.05, 0.10], radius: 0.02}}
  ignore: [[panda_link5, panda_link7]]
