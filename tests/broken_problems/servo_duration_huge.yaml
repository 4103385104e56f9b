# expect: inputs.duration: asks for 1,000,000,000,000 servo periods
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.5, 0.5], duration: 1.0e9}
