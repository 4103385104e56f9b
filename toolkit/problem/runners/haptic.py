"""The runner of haptic rendering on the simulated device, and the loop it builds."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import InputError, ProblemFileError
from ...haptics import (
    Box,
    GuidanceLine,
    GuidancePath,
    HapticLoop,
    PassivityController,
    Plane,
    Scene,
    SimulatedDevice,
    Sphere,
    UserHand,
    stiffness_sweep,
)
from ...ik.limits import HalfSpace
from .context import Context, Outcome

MAX_HAPTIC_TICKS = 200_000
"""Most servo ticks a haptic problem may simulate, sweep included (200 s at 1 kHz)."""


def _haptic_items(c: Context, start: np.ndarray) -> tuple[list, list]:
    """The scene's items from the file (positions from the start tool point), and the open-core
    half-spaces among them (for the violation check)."""
    items: list = []
    half_spaces: list[HalfSpace] = []
    for k, spec in enumerate(c.inputs.scene):
        where = f"inputs.scene[{k}]"
        try:
            _haptic_item(c, spec, where, k, start, items, half_spaces)
        except InputError as exc:
            raise ProblemFileError(
                exc.message, file=c.file, field=f"{where}.{exc.field}", value=exc.value
            ) from None
    return items, half_spaces


def _haptic_item(c: Context, spec, where: str, k: int, start, items: list, half_spaces: list) -> None:
    """One scene item from the file, appended to ``items`` (and ``half_spaces``)."""

    def need(name: str, length: int | None = 3, spec=spec, where=where):
        value = getattr(spec, name)
        if value is None:
            raise ProblemFileError(f"a {spec.type} needs {name}", file=c.file, field=f"{where}.{name}")
        return c.vector(value, length, f"{where}.{name}") if length else c.scalar(value, f"{where}.{name}")

    material: dict[str, Any] = {
        "stiffness": c.scalar(spec.stiffness, f"{where}.stiffness"),
        "damping": c.scalar(spec.damping, f"{where}.damping"),
    }
    name: dict[str, Any] = {"name": spec.name or f"{spec.type} {k}"}
    t = spec.type
    if t in ("plane", "half_space"):
        normal = c.unit(need("normal"), f"{where}.normal")
        point = start + (c.vector(spec.offset, 3, f"{where}.offset") if spec.offset is not None else 0.0)
        friction = c.scalar(spec.friction, f"{where}.friction")
        if t == "plane":
            items.append(Plane(normal, float(normal @ point), friction=friction, **material, **name))
        else:
            h = HalfSpace("tool", normal, float(normal @ point), name=name["name"])
            half_spaces.append(h)
            items.append(Plane.from_half_space(h, friction=friction, **material))
    elif t == "sphere":
        items.append(
            Sphere(
                start + need("centre"),
                need("radius", None),
                friction=c.scalar(spec.friction, f"{where}.friction"),
                **material,
                **name,
            )
        )
    elif t == "box":
        items.append(
            Box(
                start + need("centre"),
                need("half_sizes"),
                friction=c.scalar(spec.friction, f"{where}.friction"),
                **material,
                **name,
            )
        )
    elif t == "guidance_line":
        cap = c.scalar(spec.max_force, f"{where}.max_force")
        items.append(
            GuidanceLine(start + need("point"), need("direction"), max_force=cap, **material, **name)
        )
    else:
        if not spec.points:
            raise ProblemFileError("a guidance_path needs points", file=c.file, field=f"{where}.points")
        points = [start + c.vector(p, 3, f"{where}.points[{j}]") for j, p in enumerate(spec.points)]
        cap = c.scalar(spec.max_force, f"{where}.max_force")
        items.append(GuidancePath(points, max_force=cap, **material, **name))


def build_haptic_loop(c: Context, rate: float | None = None, watchdog: float | None = 3.0):
    """The device, scene and loop a ``haptic_rendering`` problem describes: (loop, half-spaces).
    ``watchdog``: the loop's deadline in periods (None: none).

    Raises:
        ProblemFileError: naming the field of a bad shape, hand or option.
    """

    r, i, o = c.robot, c.inputs, c.options
    q0 = c.q(i.q0, "inputs.q0")
    start = r.position(q0)
    h = i.hand
    path = tuple(tuple(c.vector(w, 4, f"inputs.hand.path[{k}]")) for k, w in enumerate(h.path))
    try:
        hand = UserHand(
            c.scalar(h.mass, "inputs.hand.mass"),
            c.scalar(h.stiffness, "inputs.hand.stiffness"),
            c.scalar(h.damping, "inputs.hand.damping"),
            path,
        )
        items, half_spaces = _haptic_items(c, start)
        device = SimulatedDevice(
            r,
            q0,
            hand=hand,
            encoder_counts=o.encoder_counts,
            velocity_cutoff=o.velocity_cutoff,
            substep=o.substep,
        )
        rate = o.rate if rate is None else rate
        pc = PassivityController(1.0 / rate, max_damping=o.max_damping) if o.passivity else None
        loop = HapticLoop(device, Scene(items), rate=rate, passivity=pc, watchdog=watchdog)
    except InputError as exc:
        field_name = exc.field or ""
        where = "inputs.hand" if field_name.startswith("hand") else "inputs.scene"
        raise ProblemFileError(
            exc.message, file=c.file, field=f"{where}: {field_name}", value=exc.value
        ) from None
    return loop, half_spaces


def run_haptic_rendering(c: Context) -> Outcome:
    """The scene rendered for ``duration`` (non-realtime: deterministic), and with
    ``options.sweep`` the largest stable wall without and with the passivity controller.

    Results: ``proxy_min_distance`` (the proxy's smallest distance from any shape over the run
    [m]; ≥ 0: never inside), ``max_penetration`` [m], ``max_contacts`` (shapes touched at once:
    2 on an edge between shapes, 3 in a corner), ``touched`` (their names), ``spring_law_error``
    (over the ticks touching one undamped, frictionless shape, without a passivity controller, the largest
    ‖F − K (proxy − device)‖ [N]; ``spring_law_ticks`` of them), ``half_space_violation``
    (largest ``normal · proxy − offset`` of the open-core half-spaces [m]; ≤ 0: kept),
    ``fixture_distance`` (the device's final distance from the nearest guidance curve [m]),
    ``final_force`` [N], ``max_force`` [N], ``saturated_ticks``, ``energy_min`` [J] (the
    passivity observer, with ``passivity``), ``ticks``."""
    i, o = c.inputs, c.options
    duration = c.scalar(i.duration, "inputs.duration")
    ticks = round(duration * o.rate)
    sweep_ks = None if o.sweep is None else c.vector(o.sweep, None, "options.sweep")
    total = ticks + (0 if sweep_ks is None else 2 * len(sweep_ks) * round(1.5 * o.rate))
    if duration <= 0 or total > MAX_HAPTIC_TICKS:
        raise ProblemFileError(
            f"asks for {total:,} servo ticks (duration × rate, and 1.5 s twice per swept stiffness); "
            f"between 1 and {MAX_HAPTIC_TICKS:,} are allowed",
            file=c.file,
            field="inputs.duration",
            value=i.duration,
        )
    loop, half_spaces = build_haptic_loop(c)
    run = loop.run(duration, realtime=False)
    results, units = _contact_results(loop, run)
    _scene_results(loop, run, half_spaces, results, units)
    scene = loop.scene
    series = {
        "t": run.t,
        "q": run.q[:: max(1, len(run.t) // 200)],
        "haptic_scene": scene,
        "proxy_path": run.proxy,
        "device_path": run.position,
        "haptic_force": run.force_desired,
        "haptic_penetration": run.penetration,
        "haptic_contacts": run.contacts,
    }
    if sweep_ks is not None:
        _sweep(c, sweep_ks, results, units, series)
    return Outcome(results, units, series, c.joint_variables(run.q[0]))


def _contact_results(loop: HapticLoop, run) -> tuple[dict, dict[str, str]]:
    """What the run's contacts were: distances, shapes touched, the spring law's error, forces."""
    scene, proxy = loop.scene, loop.proxy
    shapes = scene.shapes
    distances = np.array([min((s.support(x)[2] for s in shapes), default=np.inf) for x in run.proxy])
    touched: set[str] = set()
    errors = []
    plain = loop.passivity is None  # the spring law holds for the proxy's own force
    # the active shapes per tick, again from the recorded proxy (the loop records only their count)
    for k in np.flatnonzero(run.contacts):
        near = [s for s in shapes if s.support(run.proxy[k])[2] <= 10 * proxy.skin]
        touched.update(s.name for s in near)
        if len(near) == 1 and near[0].damping == 0 and near[0].friction == 0 and not scene.fixtures and plain:
            law = near[0].stiffness * (run.proxy[k] - run.position[k])
            errors.append(float(np.linalg.norm(run.force_desired[k] - law)))
    results = {
        "proxy_min_distance": float(distances.min()) if shapes else 0.0,
        "max_penetration": float(run.penetration.max()),
        "max_contacts": int(run.contacts.max()),
        "touched": sorted(touched),
        "spring_law_error": max(errors, default=0.0),
        "spring_law_ticks": len(errors),
        "final_force": run.forces[-1],
        "max_force": float(np.linalg.norm(run.forces, axis=1).max()),
        "saturated_ticks": int(np.sum(run.scale < 1)),
        "ticks": len(run.t),
    }
    units = {
        "proxy_min_distance": "m",
        "max_penetration": "m",
        "spring_law_error": "N",
        "final_force": "N",
        "max_force": "N",
    }
    return results, units


def _scene_results(loop: HapticLoop, run, half_spaces: list, results: dict, units: dict) -> None:
    """The open-core half-spaces' violation, the fixtures' distance and the passivity
    observer's figures, where the scene has them (added in place)."""
    if half_spaces:
        results["half_space_violation"] = max(
            float(np.max(run.proxy @ h.normal - h.offset)) for h in half_spaces
        )
        units["half_space_violation"] = "m"
    if loop.scene.fixtures:
        p = run.position[-1]
        results["fixture_distance"] = min(
            float(np.linalg.norm(f.nearest(p)[0] - p)) for f in loop.scene.fixtures
        )
        units["fixture_distance"] = "m"
    if loop.passivity is not None:
        results["energy_min"] = float(run.energy.min())
        results["pc_max_damping"] = float(run.pc_damping.max())
        units.update({"energy_min": "J", "pc_max_damping": "N·s/m"})


def _or_none(flags: np.ndarray | None) -> np.ndarray:
    """A sweep's flags with the controller (a :class:`~toolkit.haptics.LoopTrial` always has them)."""
    return np.zeros(0, bool) if flags is None else flags


def _sweep(c: Context, stiffnesses: np.ndarray, results: dict, units: dict, series: dict) -> None:
    """``options.sweep``: the largest stable wall without and with the passivity controller
    (:func:`toolkit.haptics.stiffness_sweep`), its results added in place."""
    i, o = c.inputs, c.options
    sweep = stiffness_sweep(
        c.robot,
        c.q(i.q0, "inputs.q0"),
        stiffnesses,
        rate=o.rate,
        hand=UserHand(
            c.scalar(i.hand.mass, "inputs.hand.mass"),
            c.scalar(i.hand.stiffness, "inputs.hand.stiffness"),
            c.scalar(i.hand.damping, "inputs.hand.damping"),
        ),
        max_damping=o.max_damping,
        encoder_counts=o.encoder_counts,
        velocity_cutoff=o.velocity_cutoff,
        substep=o.substep,
        progress=c.progress,
    )
    results.update(
        {
            "sweep_stiffness": sweep.stiffness,
            "sweep_stable": [bool(x) for x in sweep.stable],
            "sweep_stable_with_pc": [bool(x) for x in _or_none(sweep.stable_with_pc)],
            "largest_stable_stiffness": sweep.largest_stable,
            "largest_stable_stiffness_with_pc": sweep.largest_stable_with_pc,
            "passivity_bound": sweep.passivity_bound,
        }
    )
    units.update(
        {
            "sweep_stiffness": "N/m",
            "largest_stable_stiffness": "N/m",
            "largest_stable_stiffness_with_pc": "N/m",
            "passivity_bound": "N/m",
        }
    )
    series["sweep"] = sweep
