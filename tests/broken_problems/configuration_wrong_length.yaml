# expect: configurations[1].q: expected 3 values, got 2
title: t
robot: phantom
kind: jacobian
configurations:
  - {q: [0, 0.2, 0.3]}
  - {q: [0, 0.2]}
expect:
  - {quantity: det, value: 0}
