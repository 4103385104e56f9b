# Sheet, RRPR, questions 5-6, with L1 = L3 = 0: "5) px = d3 C2, py = d3 S1 S2 + L2 C1,
# pz = −d3 C1 S2 + L2 S1 + L0; 6) px² + (pz − L0)² = d3² S2² + L2²;
# px² + py² + (pz − L0)² = d3² + L2² → d3 = √(px² + py² + (pz − L0)² − L2²) ≥ 0."
# Corrected: the first line of Q6 should read py² + (pz − L0)² = d3² S2² + L2² (py, not px:
# the cross terms 2 d3 L2 S1 S2 C1 cancel between py² and (pz − L0)²; px² = d3² C2² is what
# the second line adds). Both identities at four configurations, one at d3 = 0 (O4 = O2, on
# the axis of joint 2: (0, L2 C1, L0 + L2 S1) = O1 + L2 z1), three with every sine and cosine
# nonzero.
title: RRPR Q5–Q6 — with L1 = L3 = 0, px² + py² + (pz − L0)² = d3² + L2² as an identity
source: sheet RRPR Q5–Q6
question: With L1 = L3 = 0, write the forward model and the identity that gives d3.
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: forward_model
configurations:
  - {q: [0.3, 0.5, 0, 0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
  - {q: [1.1, -0.4, 0.1, 0]}
expect:
  - quantity: position
    value: ["d3*cos(theta2)", "d3*sin(theta1)*sin(theta2) + L2*cos(theta1)", "-d3*cos(theta1)*sin(theta2) + L2*sin(theta1) + L0"]
    tol: 1e-15
    note: "Q5"
  - {quantity: "position[1]**2 + (position[2] - L0)**2", value: "d3**2*sin(theta2)**2 + L2**2", tol: 1e-15,
     note: "Q6, first line, corrected: py², not px²"}
  - {quantity: "position[0]**2 + position[1]**2 + (position[2] - L0)**2", value: "d3**2 + L2**2", tol: 1e-15,
     note: "Q6: the sphere of radius √(d3² + L2²) about (0, 0, L0)"}
