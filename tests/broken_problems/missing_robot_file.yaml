# expect: no such robot file
title: t
robot: nowhere/arm.yaml
kind: jacobian
inputs: {q: [0, 0, 0]}
