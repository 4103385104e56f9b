# Beyond the sheet: a 6R arm from a published DH table (robots/puma560.yaml). Its wrist centre (the
# tool point) does not move with joints 4-6, so det J is of joints 1-3: the elbow singularity
# (the wrist centre on the line of the upper arm, d4 cos q3 + a3 sin q3 = 0, so
# q3 = atan2(−d4, a3) within the range −225°..45°) and the shoulder singularity (the wrist centre
# on the axis of joint 1). Coefficients of 0.4318 m and 0.0203 m must not hide them.
title: Puma 560 — the position singular set (elbow and shoulder)
source: beyond the sheet (Corke 2007's DH table of the Puma 560)
question: Derive where the Puma 560's wrist centre loses a direction of motion, with a configuration of each.
robot: puma560
kind: singular_set
expect:
  - {quantity: factors, op: contains, value: "a3*sin(q3) + d4*cos(q3) = 0"}
  - {quantity: factors, op: contains, value: "a2*cos(q2) + a3*cos(q2 + q3) - d4*sin(q2 + q3) = 0"}
  - {quantity: "examples[0][2]", value: "atan2(-d4, a3)", tol: 1e-9, note: "the elbow singularity within q3's range"}
