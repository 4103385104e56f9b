"""Bounds on the numbers of a rendered contact — a haptic shape's, a virtual wall's, a hand's —
in one module below the haptic shapes (:mod:`toolkit.haptics.shapes`)."""

MAX_STIFFNESS = 1e6
"""Largest stiffness a shape, fixture or wall accepts [N/m] (a thousand times the Omni's 700 N/m)."""
MAX_DAMPING = 1e4
"""Largest damping accepted [N·s/m]."""
MAX_FRICTION = 10.0
"""Largest Coulomb coefficient accepted."""
