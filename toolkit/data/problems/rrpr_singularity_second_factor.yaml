# Beyond the sheet: the RRPR singularity the sheet misses, L3 cos θ2 + d3 sin θ2 = 0:
# O4 on the line through O2 parallel to the axis of joint 1 (columns 1 and 2 colinear).
title: RRPR — singular where L3 cos θ2 + d3 sin θ2 = 0
source: beyond the sheet
question: Check the second factor of det J at θ2 = 2.5 rad, d3 = −L3/tan(2.5).
robot: rrpr
kind: singularity
inputs: {q: [0.3, 2.5, "-L3/tan(2.5)", 0]}
expect:
  - {quantity: singular, op: is, value: true}
