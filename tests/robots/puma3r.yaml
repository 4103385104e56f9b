# The first three joints of the Puma 560 (standard DH, Corke's Robotics Toolbox table), tool at
# the origin of DH frame 3: a 3R arm with a shoulder offset and no closed form in the toolkit.
name: puma3r
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0, a: 0, alpha: pi/2, limits: {lower: -2.79, upper: 2.79, velocity: 2, effort: 50}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: 0.4318, alpha: 0, limits: {lower: -3.93, upper: 0.79, velocity: 2, effort: 50}}
  - {name: q3, type: revolute, theta: 0, d: 0.15005, a: 0.0203, alpha: -pi/2, limits: {lower: -0.79, upper: 3.93, velocity: 2, effort: 50}}
bodies:
  - {mass: 0.0, com: [0, 0, 0]}
  - {mass: 17.4, com: [-0.3638, 0.006, 0.2275]}
  - {mass: 4.8, com: [-0.0203, -0.0141, 0.070]}
