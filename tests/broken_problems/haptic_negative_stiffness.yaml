# expect: inputs.scene[0].stiffness: expected a finite number >= 0
title: t
robot: phantom
kind: haptic_rendering
inputs: {q0: [0, 0.6, 0.7], scene: [{type: plane, normal: [0, 0, 1], offset: [0, 0, -0.01], stiffness: -5}]}
