# Beyond the sheet: the real PHANTOM Omni (robots/omni.yaml) has its elbow range as a coupled
# limit, −0.81 ≤ shoulder + elbow ≤ 1.25 rad (its parallelogram: the file's joint_constraints
# row), which every solver honours by default. A 3 cm vertical circle in front of the start asks
# for more than 1.25 on part of it (1.25 is reached): the step never crosses the row and tracks
# the rest.
title: Omni — tracking a circle into its parallelogram limit shoulder + elbow ≤ 1.25 rad
source: beyond the sheet (robots/omni.yaml; SPEC §8)
question: >
  Track a vertical circle of radius 3 cm with the Omni from (waist, shoulder, elbow) = (0, 0.5,
  0.6). Is its parallelogram limit crossed? Is it active?
robot: omni
kind: tracking
inputs:
  q0: [0.0, 0.5, 0.6]
  circle: {centre_q: [0.0, 0.5, 0.6], radius: 0.03, normal: [0, 1, 0], period: 2.0, offset: [-0.03, 0, 0]}
  duration: 2.0
  dt: 0.001
expect:
  - {quantity: "constraint_violation[0]", op: "<=", value: 1e-10, tol: 0, note: "the parallelogram row, never crossed"}
  - {quantity: "constraint_active_fraction[0]", op: ">=", value: 0.05, tol: 0, note: "and active"}
  - {quantity: failed_steps, value: 0, tol: 0}
  - {quantity: within_limits, op: is, value: true}
