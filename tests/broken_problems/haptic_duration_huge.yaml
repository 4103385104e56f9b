# expect: inputs.duration: asks for 1,000,000,000 servo ticks
title: t
robot: phantom
kind: haptic_rendering
inputs: {q0: [0, 0.6, 0.7], duration: 1e6}
