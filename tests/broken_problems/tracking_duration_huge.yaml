# expect: inputs.duration: gives 1,000,000,000,000 steps of dt
title: t
robot: phantom
kind: tracking
inputs: {q0: [0, 0.5, 0.5], circle: {centre_q: [0, 0.5, 0.5], radius: 0.01}, duration: 1.0e9, dt: 0.001}
