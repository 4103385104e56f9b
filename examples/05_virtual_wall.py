"""The PHANTOM's 1 kHz force servo rendering a 400 N/m virtual wall while the hand pushes the
stylus 5 mm into it (Pinocchio forward dynamics, motors, encoder quantisation).
Run: python examples/05_virtual_wall.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _common import QUICK, save  # noqa: E402

import toolkit  # noqa: E402
from toolkit.haptics import Plane, UserHand, simulate_wall  # noqa: E402

robot = toolkit.load_robot("phantom")
q0 = np.array([0.0, 0.6, 0.7])
wall = Plane([0.0, 0, 1], robot.position(q0)[2] - 0.01, stiffness=400.0)  # 1 cm below, solid under it
# no mass, its reference pushed 15 mm down in 0.5 s, then held
hand = UserHand(mass=0.0, stiffness=300.0, damping=3.0, path=((0, 0, 0, 0), (0.5, 0, 0, -0.015)))
sim = simulate_wall(robot, wall, q0, duration=0.8 if QUICK else 1.5, hand=hand)
print(
    f"{len(sim.t)} servo ticks: stable {sim.stable}; final penetration {sim.penetration[-1] * 1e3:.3f} mm, "
    f"force {sim.force_produced[-1] @ wall.normal:.3f} N (K δ = {400 * sim.penetration[-1]:.3f} N)"
)
fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
a.plot(sim.t, sim.force_desired @ wall.normal, label="desired K δ")
a.plot(sim.t, sim.force_produced @ wall.normal, label="produced")
a.set_ylabel("force along the normal [N]")
a.legend(loc="lower right")
b.plot(sim.t, 1e3 * sim.penetration)
b.set_ylabel("penetration δ [mm]")
b.set_xlabel("t [s]")
a.set_title("a 400 N/m wall at 1 kHz (steps: the encoder's 15,000 counts/rev)")
save(fig, "05_virtual_wall.png")
