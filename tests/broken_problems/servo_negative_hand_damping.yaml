# expect: inputs.hand.damping: expected a finite number >= 0, got -3.0
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.5, 0.5], hand: {damping: -3}}
