"""Figures (matplotlib, PNG) where a person would rather look than read.

Each function takes a problem result (or a robot) and writes one PNG; all use the Agg
backend, so no screen is needed.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from .robot import Robot  # noqa: E402
from .singularity import singular_set  # noqa: E402


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def workspace(result, path: Path) -> Path:
    """Reachable points, side view (y, z) and top view (x, y), probes marked, the inner ball drawn."""
    s, out = result.outcome.series, result.outcome.results
    pts, centre = s["points"], s["centre"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, (i, j), name in zip(axes, [(1, 2), (0, 1)], ["side view", "top view"]):
        ax.hexbin(pts[:, i], pts[:, j], gridsize=70, cmap="Blues", mincnt=1, bins="log", linewidths=0)
        ax.plot([], [], "s", color="tab:blue", alpha=0.6, label="reachable (sample density)")
        for r, style, label in (
            (out["reach_min"], "--", "nearest reachable distance"),
            (out["reach_max"], ":", "farthest reachable distance"),
        ):
            t = np.linspace(0, 2 * np.pi, 200)
            ax.plot(centre[i] + r * np.cos(t), centre[j] + r * np.sin(t), style, color="k", lw=1, label=label)
        for p, ok in zip(s["probes"], s["probe_reachable"]):
            ax.plot(
                p[i],
                p[j],
                "o" if ok else "x",
                color="tab:green" if ok else "tab:red",
                ms=8,
                label="probe: reachable" if ok else "probe: not reachable",
            )
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        ax.set_title(f"{result.problem.robot.name}: {name}")
        handles, labels = ax.get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        ax.legend(unique.values(), unique.keys(), fontsize=7, loc="upper right")
    return _save(fig, path)


def sigma_map(robot: Robot, path: Path, resolution: int = 120) -> Path:
    """σ_min of J over the two joints of the singular set, the set's factors drawn as curves."""
    sset = singular_set(robot)
    involved = []
    for f in sset.factors:
        for j in f.joints:
            if j not in involved:
                involved.append(j)
    if len(involved) < 2:
        others = [n for n in robot.joint_names if n not in involved]
        involved = (involved + others)[:2]
    names = robot.joint_names
    i, k = names.index(involved[0]), names.index(involved[1])
    lo, hi = robot.lower.copy(), robot.upper.copy()
    span = hi - lo
    a = np.linspace(lo[i] - 0.1 * span[i], hi[i] + 0.1 * span[i], resolution)
    b = np.linspace(lo[k] - 0.1 * span[k], hi[k] + 0.1 * span[k], resolution)
    q = (lo + hi) / 2
    sigma = np.zeros((len(b), len(a)))
    for r, y in enumerate(b):
        for c, x in enumerate(a):
            q[i], q[k] = x, y
            sigma[r, c] = np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]
    fig, ax = plt.subplots(figsize=(7, 5.2))
    mesh = ax.pcolormesh(a, b, sigma, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="σ_min of J [m/rad]")
    A, B = np.meshgrid(a, b)
    params = {sp.Symbol(n, real=True): v for n, v in robot.params.items()}
    colors = ["tab:red", "white", "tab:orange", "magenta"]
    for f, color in zip(sset.factors, colors):
        expr = f.expression.subs(params)
        fixed = {
            sp.Symbol(n, real=True): float(q0)
            for n, q0 in zip(names, (lo + hi) / 2)
            if n not in (names[i], names[k])
        }
        fn = sp.lambdify(
            (sp.Symbol(names[i], real=True), sp.Symbol(names[k], real=True)), expr.subs(fixed), "numpy"
        )
        Z = np.broadcast_to(np.asarray(fn(A, B), dtype=float), A.shape)
        ax.contour(A, B, Z, levels=[0.0], colors=[color], linewidths=2)
        ax.plot([], [], color=color, lw=2, label=f.equation)
    ax.add_patch(
        plt.Rectangle(
            (lo[i], lo[k]), span[i], span[k], fill=False, ls="--", ec="k", lw=1, label="joint limits"
        )
    )
    ax.set_xlabel(f"{names[i]} [{'rad' if robot.description.joints[i].revolute else 'm'}]")
    ax.set_ylabel(f"{names[k]} [{'rad' if robot.description.joints[k].revolute else 'm'}]")
    ax.set_title(f"{robot.name}: σ_min over joint space, singular set drawn")
    ax.legend(fontsize=8, loc="upper right", framealpha=0.8)
    return _save(fig, path)


def tracking(result, path: Path) -> Path:
    """Tracking error and joint positions against their limits, over time."""
    s, robot = result.outcome.series, result.problem.robot
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    axes[0].semilogy(s["t"], np.maximum(s["error"], 1e-12), color="tab:blue")
    axes[0].set_ylabel("tracking error [m]")
    axes[0].set_title(f"{result.problem.spec.title}")
    for j, name in enumerate(robot.joint_names):
        (line,) = axes[1].plot(s["t"], s["q"][:, j], label=name)
        for limit in (robot.lower[j], robot.upper[j]):
            axes[1].axhline(limit, color=line.get_color(), ls="--", lw=0.8)
    axes[1].set_ylabel("joint values [rad | m] (limits dashed)")
    axes[1].set_xlabel("t [s]")
    axes[1].legend(fontsize=8)
    return _save(fig, path)


def wall(result, path: Path) -> Path:
    """Force along the wall normal (desired and produced) and penetration, over time."""
    s, out = result.outcome.series, result.outcome.results
    panels = 3 if "sweep_stiffness" in s else 2
    fig, axes = plt.subplots(panels, 1, figsize=(8, 2.8 * panels))
    axes[0].plot(s["t"], s["force_desired"], label="desired K δ − B v", color="tab:red")
    axes[0].plot(s["t"], s["force_produced"], label="produced by the motors", color="tab:green", alpha=0.8)
    axes[0].set_ylabel("force along the normal [N]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(result.problem.spec.title)
    axes[1].plot(s["t"], 1e3 * s["penetration"], color="tab:blue")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_ylabel("penetration [mm]")
    axes[1].set_xlabel("t [s]")
    if panels == 3:
        ks, ok = s["sweep_stiffness"], s["sweep_stable"]
        axes[2].semilogx(ks[ok], np.ones(ok.sum()), "o", color="tab:green", label="stable")
        axes[2].semilogx(ks[~ok], np.zeros((~ok).sum()), "x", color="tab:red", label="unstable", ms=9)
        axes[2].axvline(out["passivity_bound"], color="k", ls="--", label="passivity bound 2(b−|B|)/T")
        axes[2].axvline(out["nominal_maximum"], color="tab:orange", ls=":", label="nominal maximum")
        axes[2].set_yticks([0, 1], ["unstable", "stable"])
        axes[2].set_xlabel("wall stiffness K [N/m]")
        axes[2].legend(fontsize=8)
    return _save(fig, path)


def for_result(result, folder: Path) -> list[Path]:
    """Every figure that the kind of this result has."""
    stem = Path(result.problem.file).stem
    kind = result.problem.kind
    if kind == "workspace":
        return [workspace(result, folder / f"{stem}.png")]
    if kind == "tracking":
        return [tracking(result, folder / f"{stem}.png")]
    if kind == "force_servo":
        return [wall(result, folder / f"{stem}.png")]
    if kind == "singular_set":
        return [sigma_map(result.problem.robot, folder / f"{stem}.png")]
    if kind in ("haptic_rendering", "force_capability"):
        from .haptics.plots import for_result as haptics_figures

        return haptics_figures(result, folder)
    return []
