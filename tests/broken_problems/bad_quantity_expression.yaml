# expect: expect[0].quantity: cannot evaluate quantity 'position[0] + speed'
title: t
robot: phantom
kind: forward_model
inputs: {q: [0, 0.2, 0.3]}
expect:
  - {quantity: "position[0] + speed", value: 0}
