# expect: inputs.wall.normal: must not be zero
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.6, 0.7], wall: {normal: [0, 0, 0]}}
