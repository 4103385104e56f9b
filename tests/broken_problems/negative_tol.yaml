# expect: expect[0].tol: Input should be greater than or equal to 0
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: det, value: 0, tol: -1}
