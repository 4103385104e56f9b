# expect: options.sweep[1]: expected a finite number >= 0, got -100.0
title: t
robot: phantom
kind: force_servo
inputs: {q0: [0, 0.5, 0.5]}
options: {sweep: [100, -100]}
