# expect: params.L2: must be a finite number within ±1e+06
title: t
robot: phantom
params: {L2: 1.0e308}
kind: jacobian
inputs: {q: [0, 0, 0]}
