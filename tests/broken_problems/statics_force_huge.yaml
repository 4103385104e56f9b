# expect: inputs.F: a component of 1e+230 N is beyond the 1e+09 N
title: t
robot: phantom
kind: statics
inputs: {q: [0.1, 0.5, 0.3], F: [1.0e230, 0, 0]}
