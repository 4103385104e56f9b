# expect: options.solver: QP solver 'nosuch' is not installed
title: t
robot: phantom
kind: ik_qp
inputs: {p: [0, 0.2, 0.2]}
options: {solver: nosuch}
