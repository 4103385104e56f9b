"""Figures of the haptics problems (matplotlib, Agg): force against penetration, and the
capability slice. Imported by :func:`toolkit.plots.for_result`; matplotlib loads on use."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def force_penetration(result, path: Path) -> Path:
    """The rendered force's magnitude against the penetration ‖x_f − x_d‖, each tick in contact,
    with the line K δ of each shape's stiffness; below, the force and penetration over time."""
    from ..plots import _save, plt

    s = result.outcome.series
    depth, force = s["haptic_penetration"], np.linalg.norm(s["haptic_force"], axis=1)
    contact = s["haptic_contacts"] > 0
    fig, axes = plt.subplots(2, 1, figsize=(8, 7))
    ax = axes[0]
    ax.plot(1e3 * depth[contact], force[contact], ".", ms=3, color="tab:blue", label="ticks in contact")
    top = float(depth.max()) if depth.size else 0.0
    for shape in s["haptic_scene"].shapes:
        d = np.linspace(0.0, top, 2)
        ax.plot(
            1e3 * d, shape.stiffness * d, "--", lw=1, label=f"K δ, {shape.name} (K = {shape.stiffness:g} N/m)"
        )
    ax.set_xlabel("penetration δ = ‖proxy without friction − device‖ [mm]")
    ax.set_ylabel("force on the hand ‖F‖ [N]")
    ax.set_title(result.problem.spec.title, fontsize=9)
    ax.legend(fontsize=7)
    t = s["t"]
    axes[1].plot(t, force, color="tab:red", label="‖F‖ [N]")
    twin = axes[1].twinx()
    twin.plot(t, 1e3 * depth, color="tab:blue", alpha=0.7, label="δ [mm]")
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("force [N]", color="tab:red")
    twin.set_ylabel("penetration [mm]", color="tab:blue")
    return _save(fig, path)


def capability_slice(result, path: Path) -> Path:
    """The isotropic force over the slice of the workspace (reachable points), the pose marked."""
    from ..plots import _save, plt

    s = result.outcome.series
    m = s["capability_map"]
    iso = np.where(m.reachable, m.isotropic, np.nan)  # blank where unreachable (a picture, not a result)
    fig, ax = plt.subplots(figsize=(7, 5.6))
    mesh = ax.pcolormesh(1e3 * m.u, 1e3 * m.v, iso, shading="auto", cmap="magma")
    fig.colorbar(mesh, ax=ax, label="isotropic force [N] (largest ball within the effort limits)")
    p = s["capability_position"] - m.origin
    ax.plot(1e3 * (p @ m.axis_u), 1e3 * (p @ m.axis_v), "c*", ms=12, label="the problem's pose")
    ax.set_xlabel(f"along {np.round(m.axis_u, 3).tolist()} [mm]")
    ax.set_ylabel(f"along {np.round(m.axis_v, 3).tolist()} [mm]")
    ax.set_aspect("equal")
    ax.set_title(f"{result.problem.robot.name}: isotropic force on a slice of the workspace", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, path)


def for_result(result, folder: Path) -> list[Path]:
    """The figures of a haptics problem (none for other kinds)."""
    stem = Path(result.problem.file).stem
    series = result.outcome.series
    if result.problem.kind == "haptic_rendering":
        return [force_penetration(result, folder / f"{stem}.png")]
    if result.problem.kind == "force_capability" and "capability_map" in series:
        return [capability_slice(result, folder / f"{stem}.png")]
    return []
