# expect: title: missing field
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
