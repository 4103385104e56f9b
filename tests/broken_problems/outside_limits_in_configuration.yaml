# expect: configurations[1].q[1]: theta2 = -0.2 is outside its joint limits
title: t
robot: phantom
kind: jacobian
configurations:
  - {q: [0, 0.2, 0.3]}
  - {q: [0, -0.2, 0.3]}
expect:
  - {quantity: det, value: 0}
