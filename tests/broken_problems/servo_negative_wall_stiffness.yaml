# expect: inputs.wall.stiffness: expected a finite number >= 0, got -400.0
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.5, 0.5], wall: {stiffness: -400}}
