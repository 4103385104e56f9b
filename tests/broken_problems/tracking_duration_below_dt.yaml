# expect: inputs.duration: gives 0 steps of dt
title: t
robot: phantom
kind: tracking
inputs: {q0: [0, 0.5, 0.5], circle: {centre_q: [0, 0.5, 0.5], radius: 0.01}, duration: 0.0004, dt: 0.001}
