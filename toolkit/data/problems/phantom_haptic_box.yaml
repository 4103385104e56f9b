# Beyond the sheet: a box standing on a floor, rendered by the proxy on the simulated PHANTOM at
# 1 kHz. The hand goes down to the floor, then sideways into the box: the proxy stops in the
# edge where the floor meets the box's side (two contacts at once), with Coulomb friction on the
# floor; then it moves up along the box's side, ending 2 mm below its top.
title: "PHANTOM — a box on a floor: faces, the edge between two shapes, friction"
source: beyond the sheet (god-object with friction, Salisbury et al. 1995)
question: Does the proxy handle the edge between the floor and the box, and the box's own edge, without entering either?
robot: phantom
kind: haptic_rendering
inputs:
  q0: [0, 0.6, 0.7]
  scene:
    - {type: plane, name: floor, normal: [0, 0, 1], offset: [0, 0, -0.006], stiffness: 600, friction: 0.3}
    - {type: box, name: box, centre: [0, 0.02, 0.0], half_sizes: [0.02, 0.01, 0.006], stiffness: 600}
  hand:
    path: [[0, 0, 0, 0], [0.2, 0, 0, -0.009], [0.6, 0, 0.016, -0.009], [1.0, 0, 0.02, 0.004]]
  duration: 1.2
expect:
  - {quantity: proxy_min_distance, op: ">=", value: 0, tol: 0, note: "never inside the floor or the box"}
  - {quantity: max_contacts, op: ">=", value: 2, note: "the floor and the box's side at once"}
  - {quantity: touched, op: contains, value: floor}
  - {quantity: touched, op: contains, value: box}
