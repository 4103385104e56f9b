# expect: expect[0].quantity: unknown quantity 'jacobian'
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: jacobian, value: 0}
