# Beyond the sheet: the whole singular set of the RRPR, det J = −d3 (L3 cos θ2 + d3 sin θ2);
# the sheet finds d3 = 0, not the second factor.
title: RRPR — the full singular set, from det J
source: beyond the sheet (sheet Q7 finds d3 = 0)
question: Derive every singular configuration from det J.
robot: rrpr
kind: singular_set
expect:
  - {quantity: factors, op: contains, value: "d3 = 0"}
  - {quantity: factors, op: contains, value: "L3*cos(theta2) + d3*sin(theta2) = 0"}
