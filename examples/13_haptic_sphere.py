"""Touch a virtual sphere with a simulated PHANTOM Omni: proxy (god-object) rendering at 1 kHz.

The device (Pinocchio's ABA, motors, 15,000-count encoders, the user's hand) pushes into a sphere;
the proxy stays on its surface and the rendered force is K (proxy − device), saturated by scaling
(the direction kept). Run: python examples/13_haptic_sphere.py
"""

import numpy as np
from _common import QUICK

import toolkit
from toolkit import haptics

omni = toolkit.load_robot("omni")
hand = haptics.UserHand(path=((0.0, 0, 0, 0), (0.3, 0, 0, -0.011), (0.8, 0.012, 0, -0.011)))  # press, slide
device = toolkit.SimulatedDevice(omni, [0.0, 0.6, 0.4], hand=hand)
p0 = device.tool_position()
sphere = haptics.Sphere(p0 - [0, 0, 0.025], 0.02, stiffness=500.0)  # its top 5 mm below the tool
scene = haptics.Scene([sphere])
seconds = 0.5 if QUICK else 1.0
run = toolkit.HapticLoop(device, scene, rate=1000).run(seconds, realtime=False)
force = np.linalg.norm(run.forces, axis=1)
inside = np.linalg.norm(run.proxy - sphere.centre, axis=1) < sphere.radius - 1e-9
deepest = run.penetration.max() * 1e3
print(f"{len(run.forces)} ticks ({seconds:g} s simulated): the hand went {deepest:.2f} mm into the sphere")
print(f"largest force {force.max():.3f} N, saturated on {np.mean(run.scale < 1) * 100:.0f} % of the ticks")
print(f"the proxy inside the sphere at any tick: {bool(inside.any())}")
print("realtime=True runs the same loop on a thread at 1 kHz and reports its timing (p50, p99, overruns)")
