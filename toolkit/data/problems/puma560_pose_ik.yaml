# Beyond the sheet (issue "the open core"): a 6R arm's full IK to a pose, a 4 × 4 target: the
# error is the position and the log map of the rotation, world axes; joint limits honoured.
# The target turns the tool by Rz(0.3)·Ry(1.2) and puts it at (0.4, 0.2, 0.9) m; the check is
# the forward model of the answer itself (the pose reached), against the target's own entries.
title: Puma 560 — pose IK to Rz(0.3)·Ry(1.2) at (0.4, 0.2, 0.9) m
source: beyond the sheet (robots/puma560.yaml, its published DH table)
question: Which joint values, within the limits, put the Puma 560's tool frame at the target pose?
robot: puma560
kind: ik_qp
inputs:
  T:
    - ["cos(0.3)*cos(1.2)", "-sin(0.3)", "cos(0.3)*sin(1.2)", 0.4]
    - ["sin(0.3)*cos(1.2)", "cos(0.3)", "sin(0.3)*sin(1.2)", 0.2]
    - ["-sin(1.2)", 0, "cos(1.2)", 0.9]
    - [0, 0, 0, 1]
expect:
  - {quantity: status, op: is, value: converged}
  - {quantity: error, op: "<=", value: 1e-9, tol: 0, note: "position [m]"}
  - {quantity: orientation_error, op: "<=", value: 1e-8, tol: 0, note: "rotation [rad]"}
  - quantity: pose
    value:
      - ["cos(0.3)*cos(1.2)", "-sin(0.3)", "cos(0.3)*sin(1.2)", 0.4]
      - ["sin(0.3)*cos(1.2)", "cos(0.3)", "sin(0.3)*sin(1.2)", 0.2]
      - ["-sin(1.2)", 0, "cos(1.2)", 0.9]
      - [0, 0, 0, 1]
    tol: 1e-8
    note: "the forward model of the answer"
  - {quantity: within_limits, op: is, value: true}
