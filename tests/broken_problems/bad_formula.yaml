# expect: expect[0].value[1]: cannot evaluate 'cos(theta9)'
title: t
robot: phantom
kind: gravity
inputs: {q: [0, 0.2, 0.3]}
expect:
  - {quantity: tau, value: [0, cos(theta9), 0]}
