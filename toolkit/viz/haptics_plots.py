"""Figures of the haptics problems (matplotlib, Agg): force against penetration, and the
capability slice. Imported by :func:`toolkit.viz.plots.for_result`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figure_style import plt, save_figure, shade_spans


def force_penetration(result, path: Path) -> Path:
    """The rendered force's magnitude against the penetration ‖x_f − x_d‖, each tick in contact,
    with the line K δ of each stiffness; below, the force and the penetration over time (each
    on its own axes, contact shaded); with a stiffness sweep, how much the force swings at each
    stiffness, without and with the passivity controller."""
    s, problem = result.outcome.series, result.problem
    depth, force = s["haptic_penetration"], np.linalg.norm(s["haptic_force"], axis=1)
    contact = s["haptic_contacts"] > 0
    sweep = s.get("sweep")
    ratios = [1.3, 0.75, 0.75] + ([1.0] if sweep is not None else [])
    fig, axes = plt.subplots(
        len(ratios), 1, figsize=(8, 2.6 * sum(ratios) + 1), gridspec_kw={"height_ratios": ratios}
    )
    _force_law(axes[0], s, depth, force, contact)
    passivity = bool(getattr(problem.options, "passivity", False))
    controller = ("with" if passivity else "without") + " the passivity controller"
    if sweep is not None:
        title = f"{problem.spec.title}\ntop three panels: one run, {controller}; bottom: the sweep"
    else:
        title = problem.spec.title + (f"\n{controller}" if passivity else "")
    axes[0].set_title(title, fontsize=9)
    t = s["t"]
    for ax, values, color, label in (
        (axes[1], force, "tab:red", "force on the hand ‖F‖ [N]"),
        (axes[2], 1e3 * depth, "tab:blue", "penetration δ [mm]"),
    ):
        ax.plot(t, values, color=color, lw=0.9)
        ax.set_ylabel(label, fontsize=8)
        shade_spans(ax, t, contact, "in contact" if ax is axes[1] else None, "tab:gray")
        ax.set_xlim(t[0], t[-1])
    axes[1].legend(fontsize=7, loc="upper left")
    axes[2].set_xlabel("t [s]")
    if sweep is not None:
        _sweep_panel(axes[3], sweep)
    return save_figure(fig, path)


def _force_law(ax, s: dict, depth: np.ndarray, force: np.ndarray, contact: np.ndarray) -> None:
    """‖F‖ against δ over the ticks in contact, and K δ once per stiffness (shapes of the same
    K share a line)."""
    scene = s["haptic_scene"]
    pulled = " (the force includes the fixtures' pull)" if scene.fixtures else ""
    ax.plot(
        1e3 * depth[contact], force[contact], ".", ms=3, color="tab:blue", label="ticks in contact" + pulled
    )
    top = float(depth.max()) if depth.size else 0.0
    by_stiffness: dict[float, list[str]] = {}
    for shape in scene.shapes:
        by_stiffness.setdefault(float(shape.stiffness), []).append(shape.name)
    for (K, names), style in zip(by_stiffness.items(), ("--", ":", "-.", (0, (5, 1)))):
        d = np.linspace(0.0, top, 2)
        ax.plot(
            1e3 * d, K * d, ls=style, color="k", lw=1, label=f"K δ, {' and '.join(names)} (K = {K:g} N/m)"
        )
    ax.set_xlabel("penetration δ = ‖proxy without friction − device‖ [mm]")
    ax.set_ylabel("force on the hand ‖F‖ [N]")
    ax.legend(fontsize=7)


def _sweep_panel(ax, sweep) -> None:
    """The force's swing over the last 0.3 s of each swept run, over its mean (stable when at
    most 1 and the contact held), without and with the passivity controller."""
    ks = np.asarray(sweep.stiffness)
    for key, stable, color, label in (
        ("without_pc", sweep.stable, "tab:red", "without the passivity controller"),
        ("with_pc", sweep.stable_with_pc, "tab:green", "with it"),
    ):
        ratio = np.array([r[key]["force_ptp"] / max(abs(r[key]["force_mean"]), 1e-9) for r in sweep.runs])
        ax.loglog(ks, ratio, "-", color=color, lw=1, label=label)
        ax.loglog(ks[stable], ratio[stable], "o", color=color, ms=7)
        ax.loglog(ks[~stable], ratio[~stable], "X", color=color, ms=8)
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="swing = mean (above: unstable, X)")
    ax.axvline(
        sweep.passivity_bound,
        color="k",
        ls="--",
        lw=1,
        label=f"Colgate's bound 2b/T = {sweep.passivity_bound:.0f} N/m",
    )
    ax.set_xlabel("wall stiffness K of the sweep [N/m]")
    ax.set_ylabel("force swing / mean,\nlast 0.3 s", fontsize=8)
    ax.set_title(
        f"largest stable K: {sweep.largest_stable:g} N/m without the controller, "
        f"{sweep.largest_stable_with_pc:g} N/m with it",
        fontsize=8,
    )
    ax.legend(fontsize=7, loc="upper left")


def capability_slice(result, path: Path) -> Path:
    """The isotropic force over the slice of the workspace (reachable points), the pose marked."""

    s = result.outcome.series
    m = s["capability_slice"]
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
    return save_figure(fig, path)


def for_result(result, folder: Path) -> list[Path]:
    """The figures of a haptics problem (none for other kinds)."""
    stem = Path(result.problem.file).stem
    series = result.outcome.series
    if result.problem.kind == "haptic_rendering":
        return [force_penetration(result, folder / f"{stem}.png")]
    if result.problem.kind == "force_capability" and "capability_slice" in series:
        return [capability_slice(result, folder / f"{stem}.png")]
    return []
