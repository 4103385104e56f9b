# A design sweep of the PHANTOM's link lengths: which upper arm L2 and lower arm L3 give the
# largest force the device can render in every direction (the isotropic force, gravity included)
# everywhere in a target box? Shorter links turn the same motor torques into larger forces
# (F ~ tau / L), but must still reach the whole box within the joint limits: the best design is
# the shortest pair that covers it.
#
# The box: 10 x 6 x 8 cm (x, y, z) centred 10 cm in front of the base and 30 cm up, inside the
# reach of the sheet's `phantom` (robots/phantom.yaml: the Omni's geometry L2 = 0.134 m,
# L3 = 0.1325 m, its effort clamps 200/350/200 mN·m, the sheet's joint limits). The Omni's
# datasheet workspace (160 x 120 x 70 mm) is not covered by these limits in any placement we
# tried, hence the smaller box. The centres of mass stay at the file's d2, d3 for every design
# (gravity takes a few mN·m of the torques).
#
# Run: toolkit sweep sweeps/phantom_l2_l3_isotropic_force.yaml -o sweep-out
title: PHANTOM L2/L3 for the largest isotropic force over a 10 x 6 x 8 cm box
robot: phantom
parameters:
  L2: {from: 0.10, to: 0.18, steps: 17}    # [m] upper arm, 5 mm steps
  L3: {from: 0.08, to: 0.16, steps: 17}    # [m] lower arm, 5 mm steps
criterion:
  kind: isotropic_force
  box: {centre: [0.0, 0.10, 0.30], half_sizes: [0.05, 0.03, 0.04]}   # [m]
  points: 5                                 # 5 x 5 x 5 points of the box
