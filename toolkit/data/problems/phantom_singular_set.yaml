# Beyond the sheet: the whole singular set, det J = −L2 L3 sin θ3 (L2 cos θ2 + L3 cos(θ2+θ3)):
# the sheet finds θ3 = 0 or π, not the second factor.
title: PHANTOM — the full singular set, from det J
source: beyond the sheet (sheet Q3 finds the first factor)
question: Derive every singular configuration from det J.
robot: phantom
kind: singular_set
expect:
  - {quantity: factors, op: contains, value: "sin(theta3) = 0"}
  - {quantity: factors, op: contains, value: "L2*cos(theta2) + L3*cos(theta2 + theta3) = 0"}
