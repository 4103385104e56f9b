# expect: line 4: not valid YAML
title: broken
robot: [phantom
kind: jacobian
