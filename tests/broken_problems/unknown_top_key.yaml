# expect: colour: unknown key
title: t
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
colour: red
