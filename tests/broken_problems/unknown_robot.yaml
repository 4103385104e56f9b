# expect: robot: unknown robot 'puma'
title: t
robot: puma
kind: jacobian
inputs: {q: [0, 0, 0]}
