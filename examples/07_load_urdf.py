"""Any arm from a URDF: the bundled PHANTOM Omni (robots/omni.urdf), and the sheet's PHANTOM
written to a URDF and read back (the same model, to round-off). Run: python examples/07_load_urdf.py
"""

import tempfile
from pathlib import Path

import numpy as np

import toolkit
from toolkit.bundled import robots_dir

omni = toolkit.load_robot(robots_dir() / "omni.urdf", tool="tip")
print(omni, "frames:", omni.frame_names)
q = np.array([0.0, 0.6, 0.4])
print(f"tip at q = {q}: {np.round(omni.position(q), 6)} m; J =\n{np.round(omni.jacobian(q), 5)}")

phantom = toolkit.load_robot("phantom")
with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "phantom.urdf"
    path.write_text(phantom.to_urdf())
    again = toolkit.load_robot(path, tool="tool")
    qs = np.random.default_rng(1).uniform(phantom.lower, phantom.upper, (50, 3))
    gap = max(np.abs(again.position(q) - phantom.position(q)).max() for q in qs)
    print(f"{again}: read back from its URDF, tool points within {gap:.1e} m at 50 configurations")
print(toolkit.check_consistency(omni, samples=20))
