# expect: inputs.qq: unknown key
title: t
robot: phantom
kind: jacobian
inputs: {qq: [0, 0, 0]}
