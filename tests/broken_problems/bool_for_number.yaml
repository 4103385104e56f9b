# expect: inputs.q: expected a number or an expression string, got True
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, true, 0]}
