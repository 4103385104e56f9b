# Beyond the sheet: the singular set of the real PHANTOM Omni, in its URDF's joint values. The
# sheet's two factors come back with θ3 = elbow − 1.5 rad and L1 = 0; the URDF's numbers are
# exact rationals. Within the parallelogram's range (shoulder + elbow in −0.81..1.25 rad) the
# stretched elbow (elbow = 1.5 rad) is out of reach; the folded one (elbow = 1.5 − π) is not.
title: Omni — the singular set in the URDF's joint values
source: beyond the sheet (SPEC §3, §8)
question: Derive every singular configuration of the Omni from det J, and give one within its limits for each.
robot: omni
kind: singular_set
expect:
  - {quantity: factors, op: contains, value: "sin(elbow - 3/2) = 0"}
  - {quantity: factors, op: contains, value: "268*cos(shoulder) + 265*cos(elbow + shoulder - 3/2) = 0",
     note: "the sheet's A = L2 cos θ2 + L3 cos(θ2 + θ3) with L2 = 0.134 = 268/2000, L3 = 0.1325 = 265/2000"}
  - {quantity: "examples[0][2]", value: "1.5 - pi", tol: 1e-9, note: "the folded elbow, θ3 = −π"}
