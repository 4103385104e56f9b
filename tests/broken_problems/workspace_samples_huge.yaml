# expect: inputs.samples: Input should be less than or equal to 1000000
title: t
robot: phantom
kind: workspace
inputs: {centre: [0, 0, 0.125], samples: 1000000000000}
