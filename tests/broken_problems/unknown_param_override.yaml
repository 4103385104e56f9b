# expect: params.L9: cannot override unknown parameter
title: t
robot: phantom
params: {L9: 1.0}
kind: jacobian
inputs: {q: [0, 0, 0]}
