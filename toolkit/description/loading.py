"""Finding, reading and resolving a robot file: :func:`load_description`."""

from __future__ import annotations

from pathlib import Path

from ..bundled import bundled_robots, robots_dir
from ..errors import RobotFileError
from ..suggest import did_you_mean
from ..validation import exists, is_file
from ..yamlio import MAX_FILE_BYTES, load_yaml
from .from_dh import resolve_dh
from .from_urdf import from_urdf
from .model import DEFAULT_GRAVITY, RobotDescription
from .resolve import resolved_params
from .schema import RobotSpec, UrdfRobotSpec, validated

URDF_SUFFIXES = (".urdf",)
YAML_SUFFIXES = (".yaml", ".yml")


def _bundled_files() -> list[str]:
    return sorted(p.name for p in robots_dir().iterdir() if p.suffix in YAML_SUFFIXES + URDF_SUFFIXES)


def find_robot_file(name_or_path: str | Path) -> Path:
    """Path of a bundled robot by name (``"phantom"``), of a given YAML or URDF file, or of a
    bundled file by its file name (``"omni.urdf"``: :func:`toolkit.bundled.path`) when no such
    file is here."""
    candidate = Path(name_or_path)
    if candidate.suffix in YAML_SUFFIXES + URDF_SUFFIXES or exists(candidate):
        if is_file(candidate):
            return candidate
        bundled = robots_dir() / candidate.name
        if len(candidate.parts) == 1 and is_file(bundled):
            return bundled
        if is_file(bundled):
            hint = f"a bundled file is named without a folder: {candidate.name!r}"
        else:
            hint = did_you_mean(candidate.name, _bundled_files()) if len(candidate.parts) == 1 else ""
        raise RobotFileError("no such robot file" + (f" ({hint})" if hint else ""), file=str(candidate))
    bundled = robots_dir() / f"{name_or_path}.yaml"
    if is_file(bundled):
        return bundled
    urdfs = [f for f in _bundled_files() if f.endswith(URDF_SUFFIXES)]  # a YAML's name is the robot's
    hint = did_you_mean(str(name_or_path), bundled_robots() + urdfs)
    known = ", ".join(bundled_robots())
    raise RobotFileError(
        f"unknown robot {str(name_or_path)!r} ({hint + ' ' if hint else ''}bundled: {known}; "
        "or give a path to a .yaml or .urdf file)"
    )


def _read_text(path: Path, file: str) -> str:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise RobotFileError(f"file too large ({size:,} bytes; at most {MAX_FILE_BYTES:,})", file=file)
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=file) from None


def load_description(
    name_or_path: str | Path, params: dict[str, float] | None = None, tool: str | None = None
) -> RobotDescription:
    """Read, validate and resolve a robot file (DH YAML, URDF, or a YAML pointing at a URDF).

    Args:
        name_or_path: A bundled robot's name or the path to a ``.yaml`` or ``.urdf`` file.
        params: Parameter values overriding the file's (e.g. ``{"L1": 0.0}``); each
            name must already exist in the file (a URDF on its own has only ``g``).
        tool: For a URDF (or a YAML pointing at one): the link that ends the chain.

    Raises:
        RobotFileError: naming the file and field of the first problem found.
    """
    path = find_robot_file(name_or_path)
    file = str(path)
    if path.suffix in URDF_SUFFIXES:
        params_ = resolved_params({"g": DEFAULT_GRAVITY}, params or {}, file)
        return from_urdf(_read_text(path, file), file, tool, params_, name=None, spec=None, yaml_file=None)
    raw = load_yaml(path, RobotFileError)
    if not isinstance(raw, dict):
        raise RobotFileError("expected a mapping with name, params, base, joints, bodies", file=file)
    if "urdf" in raw:
        uspec = validated(raw, UrdfRobotSpec, file)
        params_ = resolved_params(uspec.params, params or {}, file)
        urdf_path = (
            (path.parent / uspec.urdf).resolve() if not Path(uspec.urdf).is_absolute() else Path(uspec.urdf)
        )
        if not is_file(urdf_path):
            raise RobotFileError(
                f"no such URDF file {uspec.urdf!r}", file=file, field="urdf", value=uspec.urdf
            )
        text = _read_text(urdf_path, str(urdf_path))
        return from_urdf(text, str(urdf_path), tool or uspec.tool, params_, uspec.name, uspec, file)
    if tool is not None:
        raise RobotFileError(
            "tool= is for URDF robots (a DH file's tool is its `tool:` transform)", file=file
        )
    spec = validated(raw, RobotSpec, file)
    return resolve_dh(spec, file, resolved_params(spec.params, params or {}, file))
