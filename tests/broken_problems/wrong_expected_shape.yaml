# expect: expect[0].value: expected a value of shape (3, 3)
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: J, value: [1, 2]}
