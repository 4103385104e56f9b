# expect: inputs.q[2]: theta3 = 3.5 is outside its joint limits
title: t
robot: phantom
kind: forward_model
inputs: {q: [0, 0, 3.5]}
expect:
  - {quantity: position, value: [0, 0, 0]}
