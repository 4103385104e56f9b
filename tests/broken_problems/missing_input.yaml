# expect: inputs.q: missing field
title: t
robot: phantom
kind: jacobian
inputs: {}
