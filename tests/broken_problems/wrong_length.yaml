# expect: inputs.q: expected 3 values, got 2
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0]}
