# expect: closed_form: the closed form 'phantom' needs the parameter 'L1'
title: t
robot: ../robots/phantom_without_L1.yaml
kind: jacobian
inputs: {q: [0, 0, 0]}
