"""Figures (matplotlib, PNG) where a person would rather look than read.

Each function takes a problem result (or a robot) and writes one PNG; all use the Agg
backend, so no screen is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import sympy as sp

from ..robot import Robot
from ..singular_sets import singular_set
from .figure_style import plt, save_figure, shade_spans
from .haptics_plots import for_result as haptics_figures
from .problem_scenes import half_space_text

SLICE_RESOLUTION = 110
"""Grid points per side of a workspace slice."""


def _reachable_slice(result, i: int, j: int, fixed: int, resolution: int):
    """Reachability on a grid of the plane through ``centre`` spanned by axes i, j (the axis
    ``fixed`` held at the centre's coordinate): by the closed form within the limits, else from
    the samples within a slab about the plane. Returns (a, b, reachable mask, how)."""
    s, out, robot = result.outcome.series, result.outcome.results, result.problem.robot
    centre, reach = np.asarray(s["centre"], float), out["reach_max"]
    a = np.linspace(centre[i] - 1.08 * reach, centre[i] + 1.08 * reach, resolution)
    b = np.linspace(centre[j] - 1.08 * reach, centre[j] + 1.08 * reach, resolution)
    mask = np.zeros((resolution, resolution), bool)
    if robot.closed_form_target == "position":
        p = centre.copy()
        for r_, y in enumerate(b):
            for c_, x in enumerate(a):
                p[i], p[j] = x, y
                mask[r_, c_] = bool(robot.ik(p))
        return a, b, mask, "closed-form IK within the limits at each grid point"
    pts = np.asarray(s["points"])
    slab = 0.03 * reach
    near = pts[np.abs(pts[:, fixed] - centre[fixed]) < slab]
    ia = np.clip(np.searchsorted(a, near[:, i]), 0, resolution - 1)
    ib = np.clip(np.searchsorted(b, near[:, j]), 0, resolution - 1)
    mask[ib, ia] = True
    return a, b, mask, f"samples within {100 * slab:.1f} cm of the plane"


def workspace(result, path: Path, resolution: int = SLICE_RESOLUTION) -> Path:
    """Two slices of the reachable domain through ``centre`` (vertical, x = centre; horizontal,
    z = centre), the nearest and farthest reachable distances drawn, probes marked (hollow when
    they are off the slice, with their distance from it)."""
    s, out = result.outcome.series, result.outcome.results
    centre = np.asarray(s["centre"], float)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.6))
    how = ""
    for ax, (i, j, fixed), name in zip(axes, [(1, 2, 0), (0, 1, 2)], ["vertical slice", "horizontal slice"]):
        a, b, mask, how = _reachable_slice(result, i, j, fixed, resolution)
        ax.contourf(a, b, mask.astype(float), levels=[0.5, 1.5], colors=["#9ecae1"])
        ax.contour(a, b, mask.astype(float), levels=[0.5], colors=["#3182bd"], linewidths=0.8)
        for r, style in ((out["reach_min"], "--"), (out["reach_max"], ":")):
            t = np.linspace(0, 2 * np.pi, 200)
            ax.plot(centre[i] + r * np.cos(t), centre[j] + r * np.sin(t), style, color="k", lw=1)
        for p, ok in zip(s["probes"], s["probe_reachable"]):
            off = abs(p[fixed] - centre[fixed])
            color = "tab:green" if ok else "tab:red"
            ax.plot(p[i], p[j], "o" if ok else "X", ms=9, color=color, mfc=color if off < 5e-3 else "none")
            if off >= 5e-3:
                ax.annotate(
                    f"{100 * off:.0f} cm off",
                    (p[i], p[j]),
                    xytext=(6, 6),
                    textcoords="offset points",
                    fontsize=7,
                    color=color,
                )
        cylinder = _axis_cylinder(ax, result, a, b, i, j, fixed)
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        ax.set_title(f"{name}, {'xyz'[fixed]} = {centre[fixed]:.3g} m")
    handles = [
        plt.Rectangle((0, 0), 1, 1, color="#9ecae1", label=f"reachable ({how})"),
        plt.Line2D(
            [], [], ls="--", color="k", lw=1, label=f"nearest reachable distance {out['reach_min']:.3g} m"
        ),
        plt.Line2D(
            [], [], ls=":", color="k", lw=1, label=f"farthest reachable distance {out['reach_max']:.3g} m"
        ),
        plt.Line2D([], [], marker="o", ls="", color="tab:green", label="probe: reachable"),
        plt.Line2D(
            [], [], marker="X", ls="", color="tab:red", label="probe: not reachable (hollow: off the slice)"
        ),
    ]
    if cylinder is not None:
        text = f"nearest reachable distance from the axis of joint 1: {cylinder:.3g} m (a cylinder)"
        handles.insert(3, plt.Line2D([], [], ls="-.", color="tab:purple", lw=1.2, label=text))
    fig.suptitle(f"{result.problem.robot.name}: {result.problem.spec.title}", fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.12, 1, 0.95))  # room for the legend below, the title above
    return save_figure(fig, path, layout=False)


def _axis_cylinder(ax, result, a: np.ndarray, b: np.ndarray, i: int, j: int, fixed: int) -> float | None:
    """When no sample comes nearer the axis of joint 1 than 5 % of the reach, that cylinder is
    out of reach too (the RRPR's offset L2 along the axis of joint 2): its trace on the slice,
    dash-dot; returns its radius [m], or None."""
    s, robot = result.outcome.series, result.problem.robot
    if not robot.description.joints[0].revolute:
        return None
    frame = robot.frames((robot.lower + robot.upper) / 2)[0]  # joint 1 turns about its z
    origin, axis = frame[:3, 3], frame[:3, 2]
    points = np.asarray(s["points"])
    radius = float(np.linalg.norm(np.cross(points - origin, axis), axis=1).min())
    if radius < 0.05 * result.outcome.results["reach_max"]:
        return None
    A, B = np.meshgrid(a, b)
    grid = np.zeros(A.shape + (3,))
    grid[..., i], grid[..., j], grid[..., fixed] = A, B, np.asarray(s["centre"], float)[fixed]
    distance = np.linalg.norm(np.cross(grid - origin, axis), axis=-1)
    ax.contour(A, B, distance, levels=[radius], colors=["tab:purple"], linestyles=["-."], linewidths=1.2)
    return radius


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
    fig, ax = plt.subplots(figsize=(7.4, 6.2))
    mesh = ax.pcolormesh(a, b, sigma, shading="auto", cmap="viridis")
    revolute = all(j.revolute for j in robot.description.joints)
    unit = "m/rad" if revolute else "m/rad; a prismatic column's entries are m/m"
    fig.colorbar(mesh, ax=ax, label=f"σ_min of J [{unit}]")
    A, B = np.meshgrid(a, b)
    params = {sp.Symbol(n, real=True): v for n, v in robot.params.items()}
    colors = ["tab:red", "tab:orange", "white", "magenta"]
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
    rest = [n for n in names if n not in (names[i], names[k])]
    held = ", ".join(f"{n} = {v:.3g}" for n, v in zip(names, (lo + hi) / 2) if n in rest)
    ax.set_title(
        f"{robot.name}: σ_min over joint space, singular set drawn" + (f"\n({held})" if held else "")
    )
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    return save_figure(fig, path)


def _joint_unit(robot: Robot) -> str:
    if all(j.revolute for j in robot.description.joints):
        return "rad"
    return "rad, prismatic m"


def _tracking_spans(s: dict, robot: Robot) -> list[tuple[np.ndarray, str, str]]:
    """The spans a tracking figure shades: (where, label, colour) for a joint at its limit, each
    constraint row on its boundary (a keep-out plane, a coupled limit), and σ_min below the
    threshold where the IK damps (near a singular configuration)."""
    spans = [
        (np.asarray(s.get("at_limit", np.zeros(len(s["t"]), bool))), "a joint at its limit", "tab:orange")
    ]
    for con, on in zip(s.get("constraints", []), s.get("constraint_active", [])):
        spans.append((np.asarray(on), f"on the constraint {con.name!r}", "tab:green"))
    if "sigma_threshold" in s:
        eps = s["sigma_threshold"]
        spans.append(
            (
                np.asarray(s["sigma_min"]) < eps,
                f"near-singular: σ_min < {eps:.3g} m/rad (the IK damps)",
                "tab:purple",
            )
        )
    return [(on, label, color) for on, label, color in spans if on.any()]


def tracking(result, path: Path) -> Path:
    """Tracking error and joint positions against their limits over time (shaded: a joint at a
    limit, a constraint binding, near a singular configuration), and the target circle against
    the path achieved in the circle's plane, with the trace of any keep-out plane."""
    s, robot = result.outcome.series, result.problem.robot
    fig = plt.figure(figsize=(12, 6.4))
    grid = fig.add_gridspec(2, 2, width_ratios=[1.6, 1])
    ax_err, ax_q = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0])
    spans = _tracking_spans(s, robot)
    ax_err.semilogy(s["t"], np.maximum(s["error"], 1e-12), color="tab:blue")
    ax_err.set_ylabel("tracking error [m]")
    ax_err.set_title(result.problem.spec.title, fontsize=10)
    for ax in (ax_err, ax_q):
        for on, label, color in spans:
            shade_spans(ax, s["t"], on, label if ax is ax_err else None, color)
    for j, name in enumerate(robot.joint_names):
        (line,) = ax_q.plot(s["t"], s["q"][:, j], label=name)
        for limit in (robot.lower[j], robot.upper[j]):
            ax_q.axhline(limit, color=line.get_color(), ls="--", lw=0.8)
    ax_q.set_ylabel(f"joint values [{_joint_unit(robot)}]\n(limits dashed)")
    ax_q.set_xlabel("t [s]")
    ax_q.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    if spans:
        ax_err.legend(fontsize=8, loc="lower right")
    _tracking_path(fig.add_subplot(grid[:, 1]), s, robot, spans)
    return save_figure(fig, path)


def _tracking_path(ax, s: dict, robot: Robot, spans) -> None:
    """The target circle and the achieved path in the circle's plane [mm], the points in a
    shaded span marked in its colour, and the trace of each keep-out plane."""
    targets = np.asarray(s["target"])
    achieved = np.array([robot.position(q) for q in s["q"]])
    centre = targets.mean(axis=0)
    normal = np.cross(targets[len(targets) // 4] - centre, targets[0] - centre)
    normal = normal / max(np.linalg.norm(normal), 1e-12)
    up = np.array([0.0, 0, 1]) - normal[2] * normal  # world z, in the circle's plane
    if np.linalg.norm(up) > 0.3:  # a steep circle: drawn with up as up
        v = up / np.linalg.norm(up)
        u = np.cross(v, normal)
        labels = ("across, in the circle's plane [mm]", "up (world z, in the circle's plane) [mm]")
    else:
        u = (targets[0] - centre) / max(np.linalg.norm(targets[0] - centre), 1e-12)
        v = np.cross(normal, u)
        labels = ("along the circle's first radius [mm]", "across it, in the circle's plane [mm]")

    def flat(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # [mm] along u, v
        rel = np.atleast_2d(points) - centre
        return 1e3 * rel @ u, 1e3 * rel @ v

    ax.plot(*flat(targets), color="tab:red", lw=1.5, label="target")
    ax.plot(*flat(achieved), color="tab:blue", lw=1, label="achieved")
    for on, label, color in spans:
        ax.plot(*flat(achieved[on]), ".", ms=2, color=color, label=f"achieved, {label}")
    ax.plot(*flat(achieved[0]), "o", color="tab:blue", ms=5, label="start")
    reach = float(np.abs(np.concatenate([*flat(targets), *flat(achieved)])).max())  # [mm]
    for con in s.get("constraints", []):
        if hasattr(con, "normal") and con.frame == "tool":
            _plane_trace(ax, con, centre, u, v, 1.15 * reach)
    ax.set_xlim(-1.2 * reach, 1.2 * reach)
    ax.set_ylim(-1.2 * reach, 1.2 * reach)
    ax.set_aspect("equal")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title("target vs achieved, in the circle's plane", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, frameon=False)


def _plane_trace(ax, con, centre: np.ndarray, u: np.ndarray, v: np.ndarray, half: float) -> None:
    """The line where a tool half-space's plane ``normal · p = offset`` cuts the circle's plane
    (coordinates along u, v [mm] from ``centre``), the forbidden side hatched."""
    n, d = np.asarray(con.normal), con.offset
    a, b, c0 = n @ u, n @ v, d - n @ centre  # a x + b y = c0 (x, y in m)
    if np.hypot(a, b) < 1e-9:
        return
    along = np.array([-b, a]) / np.hypot(a, b)
    foot = c0 * np.array([a, b]) / (a * a + b * b)
    ends = np.array([foot * 1e3 - half * along, foot * 1e3 + half * along])
    rule = half_space_text(n, d)
    ax.plot(
        ends[:, 0], ends[:, 1], color="k", lw=1.2, label=f"keep-out plane {con.name!r}: {rule} (grey beyond)"
    )
    out = 0.15 * half * np.array([a, b]) / np.hypot(a, b)  # towards the forbidden side, n·p > d
    ax.fill(*np.vstack([ends, ends[::-1] + out]).T, color="k", alpha=0.08, lw=0)


def wall(result, path: Path) -> Path:
    """Force along the wall normal (desired and produced) and penetration over time, with the
    wall's K in the titles and the encoder's quantisation said; with a sweep, a strip of the
    stiffnesses tried, stable or not, against the passivity bound."""
    s, out, problem = result.outcome.series, result.outcome.results, result.problem
    sweep = "sweep_stiffness" in s
    fig, axes = plt.subplots(
        3 if sweep else 2,
        1,
        figsize=(8.5, 7.6 if sweep else 6.2),
        gridspec_kw={"height_ratios": [1, 1, 0.42] if sweep else [1, 1]},
    )
    K = _wall_stiffness(result)
    t, depth = s["t"], np.asarray(s["penetration"])
    inside = depth > 0
    contact = float(t[np.argmax(inside)]) if inside.any() else None
    axes[0].plot(t, s["force_desired"], label="desired K δ − B v", color="tab:red")
    axes[0].plot(t, s["force_produced"], label="produced by the motors", color="tab:green", alpha=0.8)
    axes[0].set_ylabel("force along the normal [N]")
    axes[0].set_title(
        f"{problem.spec.title}\nwall K = {K:g} N/m; {_hand_text(problem, contact)}", fontsize=10
    )
    axes[1].plot(t, 1e3 * np.maximum(depth, 0.0), color="tab:blue", lw=0.9)
    axes[1].set_ylabel("penetration δ [mm]\n(0 outside the wall)")
    axes[1].set_xlabel("t [s]")
    for ax in axes[:2]:
        if contact is not None:
            ax.axvline(contact, color="k", ls=":", lw=1, label=f"contact from t = {contact:.2f} s")
    axes[0].legend(fontsize=8, loc="lower right")
    counts = getattr(problem.options, "encoder_counts", None)
    note = (
        f"the small steps and ripple: δ is computed from encoder angles ({counts:,} counts/rev, "
        f"{2e3 * np.pi / counts:.2f} mrad a count), so K δ moves in steps"
        if counts
        else "no encoder quantisation (exact angles)"
    )
    axes[1].set_title(f"K = {K:g} N/m; {note}", fontsize=8)
    for ax in axes[:2]:
        ax.set_xlim(s["t"][0], s["t"][-1])
    if sweep:
        ks, ok = s["sweep_stiffness"], s["sweep_stable"]
        ax = axes[2]
        ax.semilogx(ks[ok], np.zeros(ok.sum()), "o", color="tab:green", ms=9, label="stable")
        ax.semilogx(ks[~ok], np.zeros((~ok).sum()), "X", color="tab:red", ms=10, label="unstable")
        ax.axvline(out["passivity_bound"], color="k", ls="--", label="passivity bound 2(b−|B|)/T")
        ax.axvline(out["nominal_maximum"], color="tab:orange", ls=":", label="nominal maximum")
        ax.set_yticks([])
        ax.set_ylim(-1, 1)
        ax.set_xlabel("wall stiffness K of the sweep [N/m]")
        ax.set_title(f"largest stable K: {out['largest_stable_stiffness']:g} N/m", fontsize=9)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.55), ncol=4, frameon=False)
    return save_figure(fig, path)


def _hand_text(problem, contact: float | None) -> str:
    """What the hand does, from the problem's inputs: its reference moves ``push`` over
    ``push_time``, then holds; and when the stylus touches the wall."""
    hand = problem.runs[0].hand
    try:
        push, ramp = 1e3 * float(np.linalg.norm(np.array(hand.push, dtype=float))), float(hand.push_time)
        text = f"the hand's reference moves {push:.3g} mm over 0–{ramp:g} s, then holds"
    except (TypeError, ValueError):  # expressions: the run resolved them, the figure does not
        text = "the hand pushes"
    return text + ("" if contact is None else f"; contact from t = {contact:.2f} s")


def _wall_stiffness(result) -> float:
    """The wall's K [N/m], from the problem's inputs (an expression resolved by the run)."""
    try:
        return float(result.outcome.variables["wall_stiffness"])
    except (KeyError, TypeError, ValueError):
        return float("nan")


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
        return haptics_figures(result, folder)
    return []
