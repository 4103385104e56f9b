# expect: params: the 'phantom' closed forms need the parameters L1
title: t
robot: ../robots/phantom_without_L1.yaml
kind: jacobian
inputs: {q: [0, 0, 0]}
