# Beyond the sheet, at its Q4 configuration θ = 0: the set of forces the tool can apply with
# |Jᵀ F + g| ≤ τ_max (effort limits 0.200/0.350/0.200 N·m, robots/phantom.yaml). Q4's statics
# τ1 = −(L2+L3) Fx − L1 Fy, τ2 = (L2+L3) Fz, τ3 = L3 Fz give the slabs in closed form; the force
# along (L1, −(L2+L3), 0) costs no torque (Q4), so the set is unbounded along it.
title: PHANTOM — force capability at θ = 0 (the sheet's Q4), unbounded along the free force
source: beyond the sheet (Q4's configuration)
question: At θ = (0, 0, 0), which forces can the motors apply, and how large a force in every direction?
robot: phantom
kind: force_capability
inputs:
  q: [0, 0, 0]
  directions: [[0, 0, 1], [1, 0, 0], [0, 0, -1]]
expect:
  - {quantity: bounded, op: is, value: false, note: "a prism along the force the structure carries"}
  - {quantity: "lost_directions[0]", op: parallel, value: [L1, "-(L2 + L3)", 0], tol: 1e-12}
  # g2 = g (m2 d2 + m3 L2 + m3 d3) and g3 = m3 g d3 at θ = 0 (SPEC §3); τ2 = (L2+L3) Fz binds upwards
  - quantity: "max_force[0]"
    value: "(0.350 - g*(m2*d2 + m3*L2 + m3*d3))/(L2 + L3)"
    tol: 1e-12
    note: "τ2 = (L2+L3) Fz + g2 ≤ 0.350 binds before τ3 = L3 Fz + g3 ≤ 0.200"
  - {quantity: "max_force[0]", op: "<=", value: "(0.200 - g*m3*d3)/L3"}
  - {quantity: "max_force[1]", value: "0.200/(L2 + L3)", tol: 1e-12, note: "only τ1 = −(L2+L3) Fx − L1 Fy sees Fx"}
  - quantity: "max_force[2]"
    value: "(0.350 + g*(m2*d2 + m3*L2 + m3*d3))/(L2 + L3)"
    tol: 1e-12
    note: "downwards gravity helps the shoulder"
  # the largest ball about 0: each slab |c_j·F + g_j| ≤ τ_j holds a ball of radius (τ_j − |g_j|)/‖c_j‖
  - quantity: isotropic
    value: "0.200/sqrt((L2 + L3)**2 + L1**2)"
    tol: 1e-12
    note: "the waist's slab is the narrowest (g1 = 0: the waist turns about the vertical)"
  - {quantity: isotropic, op: "<=", value: "(0.350 - g*(m2*d2 + m3*L2 + m3*d3))/(L2 + L3)"}
  - {quantity: isotropic, op: "<=", value: "(0.200 - g*m3*d3)/L3"}
  - {quantity: vertex_count, value: 0}
