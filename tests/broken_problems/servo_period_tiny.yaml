# expect: options.period: must be at least 1e-06 s
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.5, 0.5]}
options: {period: 1.0e-300}
