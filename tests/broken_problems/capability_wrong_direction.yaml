# expect: inputs.directions[0]: must not be zero
title: t
robot: phantom
kind: force_capability
inputs: {q: [0, 0.5, 0.5], directions: [[0, 0, 0]]}
