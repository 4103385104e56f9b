# expect: inputs: give exactly one of p, T or target
title: t
robot: phantom
kind: ik_qp
inputs: {p: [0, 0.2, 0.2], target: {q: [0, 0, 0], offset: 0.03}}
