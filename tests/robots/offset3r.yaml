# A 3R arm with offsets along every joint axis and a skewed last twist: no closed form.
name: offset3r
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.1, a: 0.05, alpha: pi/2, limits: {lower: -3, upper: 3, velocity: 2, effort: 20}}
  - {name: q2, type: revolute, theta: 0.3, d: 0.03, a: 0.3, alpha: 0, limits: {lower: -2, upper: 2, velocity: 2, effort: 20}}
  - {name: q3, type: revolute, theta: 0, d: -0.02, a: 0.25, alpha: pi/3, limits: {lower: -2.5, upper: 2.5, velocity: 2, effort: 20}}
bodies:
  - {mass: 1.0, com: [0, 0, 0]}
  - {mass: 1.0, com: [-0.15, 0, 0]}
  - {mass: 0.5, com: [-0.12, 0, 0]}
