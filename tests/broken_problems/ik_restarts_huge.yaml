# expect: options.restarts: Input should be less than or equal to 1000
title: t
robot: phantom
kind: ik_qp
inputs: {p: [0, 0.2, 0.2]}
options: {restarts: 1000000000}
