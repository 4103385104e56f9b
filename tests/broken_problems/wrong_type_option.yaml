# expect: options.tol: Input should be a valid number
title: t
robot: phantom
kind: ik_qp
inputs: {p: [0, 0.2, 0.2]}
options: {tol: small}
