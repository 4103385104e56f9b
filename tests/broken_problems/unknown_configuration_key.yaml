# expect: configurations[0].qq: unknown key
title: t
robot: phantom
kind: jacobian
configurations:
  - {qq: [0, 0.2, 0.3]}
expect:
  - {quantity: det, value: 0}
