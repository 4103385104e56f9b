# expect: inputs.scene[0].radius: a sphere needs radius
title: t
robot: phantom
kind: haptic_rendering
inputs: {q0: [0, 0.6, 0.7], scene: [{type: sphere, centre: [0, 0, -0.02]}]}
