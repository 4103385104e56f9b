# expect: options.solverr: unknown key
title: t
robot: phantom
kind: ik_qp
inputs: {p: [0, 0.2, 0.2]}
options: {solverr: proxqp}
