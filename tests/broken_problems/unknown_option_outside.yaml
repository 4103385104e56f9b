# expect: options.outside_limits: Input should be a valid boolean
title: t
robot: phantom
kind: forward_model
inputs: {q: [0, 0.2, 0.3]}
options: {outside_limits: maybe}
expect:
  - {quantity: position, value: [0, 0, 0]}
