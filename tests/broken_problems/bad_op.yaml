# expect: expect[0].op: Input should be
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: J, op: approx, value: 0}
