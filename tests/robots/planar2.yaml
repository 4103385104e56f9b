# A planar 2R arm (two joints for a 3-D tool point: always a lost direction).
name: planar2
params: {L1: 0.3, L2: 0.2, g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0, a: L1, alpha: 0, limits: {lower: -3, upper: 3, velocity: 2, effort: 5}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: L2, alpha: 0, limits: {lower: -3, upper: 3, velocity: 2, effort: 5}}
bodies:
  - {mass: 1.0, com: [-0.15, 0, 0]}
  - {mass: 0.5, com: [-0.1, 0, 0]}
