# expect: inputs.q[2]: must be finite
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, .nan]}
