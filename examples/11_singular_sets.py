"""Where each arm is singular: det J factored symbolically (SymPy), each factor explained and
given an example configuration within the limits. Run: python examples/11_singular_sets.py
"""

import toolkit

for name in ("phantom", "rrpr"):
    print(toolkit.singular_set(toolkit.load_robot(name)))
    print()
