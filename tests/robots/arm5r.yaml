# A redundant 5R arm (for a position task): past the exact enumeration's four joints.
name: arm5r
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: pi/2, limits: {lower: -2.5, upper: 2.5, velocity: 2, effort: 20}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0, limits: {lower: -2.0, upper: 2.0, velocity: 2, effort: 20}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: 0.25, alpha: pi/2, limits: {lower: -2.5, upper: 2.5, velocity: 2, effort: 20}}
  - {name: q4, type: revolute, theta: 0, d: 0.1, a: 0, alpha: -pi/2, limits: {lower: -2.5, upper: 2.5, velocity: 2, effort: 5}}
  - {name: q5, type: revolute, theta: 0, d: 0, a: 0.08, alpha: 0, limits: {lower: -2.5, upper: 2.5, velocity: 2, effort: 5}}
bodies:
  - {mass: 1.0, com: [0, 0, 0]}
  - {mass: 1.0, com: [-0.15, 0, 0]}
  - {mass: 0.5, com: [-0.12, 0, 0]}
  - {mass: 0.2, com: [0, 0, 0]}
  - {mass: 0.1, com: [-0.04, 0, 0]}
