# expect: kind: unknown kind 'jacobean'
title: t
robot: phantom
kind: jacobean
inputs: {q: [0, 0, 0]}
