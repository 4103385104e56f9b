# Beyond the sheet: the force capability at a nominal pose, θ = (0, 0.5, 0.5), where J is
# regular: a parallelepiped of 8 vertices, each where three slabs |c_j·F + g_j| ≤ τ_j meet.
# With θ1 = 0 the Jacobian's columns (SPEC §3) are c1 = (−A, −L1, 0), c2 = (0, −B, A),
# c3 = (0, −L3 sin(θ2+θ3), L3 cos(θ2+θ3)); effort limits 0.200/0.350/0.200 N·m (robots/phantom.yaml).
title: PHANTOM — force capability at a nominal pose, against the closed forms; the map of the isotropic force
source: beyond the sheet
question: At θ = (0, 0.5, 0.5), how large a force can the tool apply in every direction, and along z?
robot: phantom
kind: force_capability
inputs:
  q: [0, 0.5, 0.5]
  directions: [[0, 0, 1], [0, 0, -1]]
  slice: {offset: [0, 0, 0], axis_u: [0, 1, 0], axis_v: [0, 0, 1], extent: 0.08, resolution: 25}
expect:
  - {quantity: bounded, op: is, value: true}
  - {quantity: vertex_count, value: 8}
  # isotropic: min_j (τ_j − |g_j|)/‖c_j‖, with A = L2 c2 + L3 c23, B = L2 s2 + L3 s23,
  # g2 = g (m2 d2 + m3 L2) c2 + m3 g d3 c23, g3 = m3 g d3 c23 (SPEC §3)
  - quantity: isotropic
    value: "0.200/sqrt((L2*cos(theta2) + L3*cos(theta2 + theta3))**2 + L1**2)"
    tol: 1e-12
    note: "the waist's slab binds here"
  - quantity: isotropic
    op: "<="
    value: "(0.350 - g*((m2*d2 + m3*L2)*cos(theta2) + m3*d3*cos(theta2 + theta3)))/sqrt((L2*cos(theta2) + L3*cos(theta2 + theta3))**2 + (L2*sin(theta2) + L3*sin(theta2 + theta3))**2)"
  - {quantity: isotropic, op: "<=", value: "(0.200 - g*m3*d3*cos(theta2 + theta3))/L3"}
  # along +z the rows c2·z = A and c3·z = L3 c23 bound it: the shoulder binds
  - quantity: "max_force[0]"
    value: "(0.350 - g*((m2*d2 + m3*L2)*cos(theta2) + m3*d3*cos(theta2 + theta3)))/(L2*cos(theta2) + L3*cos(theta2 + theta3))"
    tol: 1e-12
  - quantity: "max_force[0]"
    op: "<="
    value: "(0.200 - g*m3*d3*cos(theta2 + theta3))/(L3*cos(theta2 + theta3))"
  - {quantity: "peak - max_force[0]", op: ">=", value: 0, note: "the farthest vertex is the largest force"}
  - {quantity: map_reachable_fraction, op: ">=", value: 0.3}
  - {quantity: "map_isotropic_max - isotropic", op: ">=", value: 0, note: "the pose itself is on the slice"}
