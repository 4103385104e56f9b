# expect: inputs.q[1]: unknown parameter 'abc'
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, abc, 0]}
