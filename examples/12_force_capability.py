"""What force can the real PHANTOM Omni render, and where? Its force polytope at a pose, and the
isotropic force (the force it can give in every direction) on a vertical slice.

The effort limits are OpenHaptics' torque clamps; the datasheet says 3.3 N peak and 0.88 N
continuous. Run: python examples/12_force_capability.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _common import QUICK, save  # noqa: E402

import toolkit  # noqa: E402
from toolkit.haptics import capability_slice  # noqa: E402

omni = toolkit.load_robot("omni")
q = np.array([0.0, 0.6, 0.4])  # a nominal pose (waist, shoulder, elbow) [rad]
cap = toolkit.force_capability(omni, q)  # exact: |Jᵀ F + g(q)| ≤ τ_max
print(cap)
for name, u in (("up", [0, 0, 1]), ("down", [0, 0, -1]), ("forward", [0, 1, 0]), ("sideways", [1, 0, 0])):
    print(f"  largest force {name:<8} {cap.max_force(u):6.3f} N")
print(
    f"  isotropic {cap.isotropic:.3f} N: the datasheet's continuous 0.88 N; the 3.3 N peak is a direction's"
)
slice_map = capability_slice(omni, omni.position(q), extent=0.06, resolution=15 if QUICK else 41, q_ref=q)
# rows of the map run along z (axis_v), columns along y (axis_u); out of reach: not drawn (NaN)
force = np.where(slice_map.reachable, slice_map.isotropic, np.nan)
print(f"  slice x = x0: {np.sum(~slice_map.reachable)} of {force.size} points out of reach, left blank")
fig, ax = plt.subplots(figsize=(5.5, 4.5))
image = ax.pcolormesh(1e3 * slice_map.u, 1e3 * slice_map.v, force, shading="auto", cmap="viridis")
fig.colorbar(image, label="isotropic force [N]")
ax.plot(0, 0, "r*", ms=10, label="the pose q")
ax.set_aspect("equal")
ax.set_xlabel("y − y₀ [mm] (away from the waist axis)")
ax.set_ylabel("z − z₀ [mm]")
ax.set_title("Omni: the force it can give in every direction, x = x₀\n(blank: out of reach)")
ax.legend(loc="lower left")
save(fig, "12_force_capability.png")
