"""Pages the documentation build makes from the code, so that they cannot drift from it.

When the configuration is read, this writes, under ``docs/_generated/`` (not committed):

- ``robot-file.md``, ``problem-file.md``, ``sweep-file.md``: one table per pydantic model of
  the schemas, every field with its type, default and unit (meanings in ``field_docs.py``);
- ``static/schemas/*.schema.json``: the JSON Schemas of the three files, for editors, with the same
  descriptions (copied into the HTML output as ``_static/schemas/``);
- ``problem-kinds.md``: every problem kind, its inputs and options, and the quantities its
  checks can name, found by running every bundled problem of that kind;
- ``figures/*.png``: the figures the pages show, drawn by ``toolkit.viz.plots`` from those runs.

A schema field without an entry in ``field_docs.FIELDS`` (or an entry without a field) stops
the build.
"""

from __future__ import annotations

import functools
import importlib
import json
import re
import sys
import types
import typing
from pathlib import Path

import numpy as np
from docutils import nodes
from field_docs import FIELDS
from numpy.typing import ArrayLike
from pydantic import BaseModel
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError
from sphinx.transforms import SphinxTransform
from sphinx.util.typing import stringify_annotation

FIGURES = {  # bundled problem -> figure name used by the pages
    "phantom_singular_set": "phantom_sigma_min.png",
    "rrpr_5_unreachable_ball": "rrpr_unreachable_ball.png",
    "phantom_keep_out_plane": "phantom_keep_out_plane.png",
    "phantom_virtual_wall_sweep": "phantom_wall_sweep.png",
    "phantom_6_force_servo": "phantom_force_servo.png",
}


VALIDATED = {
    "_scalar": "number or expression",
    "_vector": "list of numbers or expressions",
    "_number": "number",
}


def _validated(metadata) -> str | None:
    """The name of a type checked by a plain validator (``Scalar``, ``Vector``, ``Number``)."""
    for item in metadata:
        name = getattr(getattr(item, "func", None), "__name__", None)
        if name in VALIDATED:
            return VALIDATED[name]
    return None


def _type_name(annotation, metadata=()) -> str:
    """A short, readable name of a field's type."""
    origin = typing.get_origin(annotation)
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if _validated(metadata):
        return _validated(metadata)
    if origin is typing.Annotated:
        return _validated(annotation.__metadata__) or _type_name(args[0])
    if origin in (typing.Union, types.UnionType):
        names = [_type_name(a) for a in args]
        return " or ".join(dict.fromkeys(names))
    if origin is typing.Literal:
        return " \\| ".join(f"`{a}`" for a in typing.get_args(annotation))
    if origin is list:
        return f"list of {_type_name(args[0])}" if args else "list"
    if origin is dict:
        return f"mapping of {_type_name(args[1])}" if len(args) == 2 else "mapping"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return f"[{annotation.__name__}](#{annotation.__name__.lower()})"
    if annotation is typing.Any:
        return "any"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(
        annotation, getattr(annotation, "__name__", str(annotation))
    )


def _default(field) -> str:
    if field.is_required():
        return "**required**"
    value = field.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return "(its defaults)"
    if value is None:
        return "none"
    return f"`{json.dumps(value, ensure_ascii=False)}`"


def _fields(model: type[BaseModel]) -> list[tuple[str, object]]:
    return [(f.alias or name, f) for name, f in model.model_fields.items()]


def _check_documented(model: type[BaseModel]) -> dict[str, tuple[str, str]]:
    docs = FIELDS.get(model.__name__)
    names = {name for name, _ in _fields(model)}
    if docs is None or set(docs) != names:
        raise ExtensionError(
            f"docs/_ext/field_docs.py: {model.__name__}: fields {sorted(names)} but documented "
            f"{sorted(docs or {})}: describe every field of the schema (and nothing else)"
        )
    return docs


def field_table(model: type[BaseModel], heading: str = "###") -> str:
    """A Markdown section: the model's docstring, then one row per field."""
    docs = _check_documented(model)
    lines = [f"{heading} {model.__name__}", ""]
    if model.__doc__ and not model.__doc__.startswith(("Usage docs", "!!! abstract")):
        lines += [" ".join(model.__doc__.split()), ""]
    if not docs:
        lines += ["No fields.", ""]
        return "\n".join(lines)
    lines += ["| field | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for name, field in _fields(model):
        unit, meaning = docs[name]
        kind = _type_name(field.annotation, field.metadata)
        lines.append(f"| `{name}` | {kind} | {_default(field)} | {unit and f'[{unit}]'} | {meaning} |")
    return "\n".join(lines + [""])


def _models(root: type[BaseModel]) -> list[type[BaseModel]]:
    """The root model and every model its fields use, depth first, each once."""
    seen: list[type[BaseModel]] = []

    def visit(annotation) -> None:
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            if annotation not in seen:
                seen.append(annotation)
                for _, f in _fields(annotation):
                    visit(f.annotation)
            return
        for arg in typing.get_args(annotation):
            visit(arg)

    visit(root)
    return seen


def _described_schema(model: type[BaseModel], title: str) -> dict:
    """The model's JSON Schema with each property's meaning and unit as its description."""
    schema = model.model_json_schema(mode="validation")
    schema["title"] = title
    blocks = [("", schema)] + list(schema.get("$defs", {}).items())
    for name, block in blocks:
        docs = FIELDS.get(name or model.__name__, {})
        for prop, body in block.get("properties", {}).items():
            if prop in docs:
                unit, meaning = docs[prop]
                body["description"] = meaning + (f" [{unit}]" if unit else "")
    return schema


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:  # unchanged files keep Sphinx's cache
        path.write_text(text)


def _file_formats(out: Path) -> None:
    from toolkit.batch.sweep import SweepSpec
    from toolkit.description import RobotSpec, UrdfRobotSpec
    from toolkit.problem.schema import KINDS, ProblemSpec

    pages = {
        "robot-file": [RobotSpec, UrdfRobotSpec],
        "problem-file": [ProblemSpec] + [m for pair in KINDS.values() for m in pair[:2]],
        "sweep-file": [SweepSpec],
    }
    for page, roots in pages.items():
        models = list(dict.fromkeys(m for root in roots for m in _models(root)))
        _write(out / f"{page}.md", "\n".join(field_table(m) for m in models))
    for name, model, title in [
        ("robot-file", RobotSpec, "toolkit robot file (DH)"),
        ("robot-file-urdf", UrdfRobotSpec, "toolkit robot file (URDF)"),
        ("problem-file", ProblemSpec, "toolkit problem file"),
        ("sweep-file", SweepSpec, "toolkit sweep file"),
    ]:
        text = json.dumps(_described_schema(model, title), indent=2, ensure_ascii=False) + "\n"
        _write(out / "static" / "schemas" / f"{name}.schema.json", text)


def _shape(value) -> str:
    array = np.asarray(value, dtype=object)
    if array.dtype == object and isinstance(value, (list, tuple)) and value and isinstance(value[0], dict):
        return "list of mappings"
    if isinstance(value, (bool, np.bool_)):
        return "boolean"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "mapping"
    shape = np.shape(value) if not isinstance(value, list) or _rectangular(value) else None
    if shape is None:
        return "list"
    return "number" if shape == () else " × ".join(map(str, shape))


def _rectangular(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _kinds(out: Path) -> None:
    """Run every bundled problem; list each kind's quantities, and draw the pages' figures."""
    from toolkit.viz import plots
    from toolkit.bundled import bundled_problems, problems_dir
    from toolkit.problem import load_problem, run_problem
    from toolkit.problem.schema import KINDS

    quantities: dict[str, dict[str, tuple[str, str, list[str]]]] = {k: {} for k in KINDS}
    for name in bundled_problems():
        path = problems_dir() / f"{name}.yaml"
        problem = load_problem(path)
        result = run_problem(problem)
        for outcome in result.outcomes:
            for key, value in outcome.results.items():
                first = (outcome.units.get(key, ""), _shape(value), [])
                unit, shape, files = quantities[problem.kind].get(key, first)
                files.append(path.stem)
                quantities[problem.kind][key] = (unit, shape, files)
        if path.stem in FIGURES:
            folder = out / "figures" / path.stem
            folder.mkdir(parents=True, exist_ok=True)
            made = plots.for_result(result, folder)
            if made:
                (out / "figures" / FIGURES[path.stem]).write_bytes(made[0].read_bytes())
    _write(out / "problem-kinds.md", _kinds_page(KINDS, quantities))


def _kinds_page(kinds: dict, quantities: dict) -> str:
    lines = []
    for kind, (inputs, options, summary) in kinds.items():
        lines += [f"## `{kind}`", "", summary[0].upper() + summary[1:] + ".", ""]
        lines += [
            f"Inputs: [{inputs.__name__}](problem-file.md#{inputs.__name__.lower()}); "
            f"options: [{options.__name__}](problem-file.md#{options.__name__.lower()}).",
            "",
        ]
        found = quantities[kind]
        if not found:
            lines += ["No bundled problem of this kind.", ""]
            continue
        lines += ["| quantity | unit | shape | in bundled problems |", "|---|---|---|---|"]
        for key, (unit, shape, files) in found.items():
            names = sorted(set(files))
            more = f" and {len(names) - 3} more" if len(names) > 3 else ""
            shown = ", ".join(f"`{n}`" for n in names[:3]) + more
            lines.append(f"| `{key}` | {unit and f'[{unit}]'} | {shape} | {shown} |")
        lines.append("")
    return "\n".join(lines)


def generate(app: Sphinx, config) -> None:
    out = Path(app.srcdir) / "_generated"
    _file_formats(out)
    _kinds(out)


IVAR = re.compile(r"^(\s*):ivar ([A-Za-z_][\w]*(?:, [A-Za-z_][\w]*)+):(.*)$")


def split_shared_fields(app, what, name, obj, options, lines: list[str]) -> None:
    """After napoleon: ``lower, upper: ...`` in an Attributes section becomes one field per name
    (Sphinx would read ``:ivar lower, upper:`` as the type ``lower`` of ``upper``)."""
    out = []
    for line in lines:
        m = IVAR.match(line)
        if m:
            out += [f"{m[1]}:ivar {n}:{m[3]}" for n in m[2].split(", ")]
        else:
            out.append(line)
    lines[:] = out


def literal_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """``|a|`` in a docstring is reST's substitution syntax: show it as the absolute value meant."""
    lines[:] = [re.sub(r"(?<![`\w])\|(\w+)\|(?![`\w])", r"``|\1|``", line) for line in lines]


_ORIGINAL: dict[str, list[str]] = {}


def keep_original(app, what, name, obj, options, lines: list[str]) -> None:
    """Before napoleon: remember a property's or attribute's docstring (see ``no_inline_type``)."""
    if what in ("property", "attribute"):
        _ORIGINAL[name] = list(lines)


def no_inline_type(app, what, name, obj, options, lines: list[str]) -> None:
    """After napoleon: napoleon reads a property docstring's first ``text: more`` as ``type:
    description``; the toolkit's never start with a type, so such a docstring is kept as written
    (the type comes from the annotation)."""
    original = _ORIGINAL.pop(name, None)
    if original and ":" in original[0] and any(line.startswith(":type:") for line in lines):
        lines[:] = original


def _exists(dotted: str) -> bool:
    """Whether ``dotted`` names an importable module or an attribute of one."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for name in parts[k:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


ALIASES = {"np": "numpy", "ca": "casadi", "sp": "sympy"}


def _scopes(module: str, cls: str) -> list[str]:
    """Where a reference made in ``module`` (and ``cls``) may name something: the class, the
    module, the modules below it (a package documented with its imported members, or a name
    the docs show at the top level), the builtins, and nowhere (a full name)."""
    below = sorted(m for m in sys.modules if module and m.startswith(module + "."))
    return [f"{module}.{cls}" if cls else "", module, *below, "builtins", ""]


def unlinked_if_real(app, env, node, contnode):
    """A Python reference Sphinx cannot link: shown as plain code when it names a real object
    (a private helper, an internal module, another project's type), else left to fail the
    build (a typo, a renamed or removed name)."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip(".~")
    head, _, rest = target.partition(".")
    target = ALIASES.get(head, head) + (f".{rest}" if rest else "")
    for scope in _scopes(node.get("py:module") or "", node.get("py:class") or ""):
        if (scope or target) and _exists(f"{scope}.{target}" if scope else target):
            return contnode
    return None


@functools.cache
def _alias_expansions() -> list[tuple[str, str]]:
    """(the text autodoc writes for an alias, its name) of the annotations' aliases whose
    value is a long union (numpy's ``ArrayLike``, :data:`toolkit.aliases.Target`), longest
    first, in the mode the conf's ``autodoc_typehints_format = "short"`` records them."""
    from toolkit.aliases import Target

    pairs = [(Target, "~toolkit.aliases.Target"), (ArrayLike, "~numpy.typing.ArrayLike")]
    return [(stringify_annotation(alias, "smart"), name) for alias, name in pairs]


def alias_names(app, what, name, obj, options, signature, return_annotation) -> None:
    """After autodoc recorded an object's type hints: the aliases by their names, not by the
    unions of numpy's private protocols they stand for."""
    annotations = app.env.current_document.autodoc_annotations.get(name)
    if not annotations:
        return
    for key, text in annotations.items():
        for expanded, short in _alias_expansions():
            text = text.replace(expanded, short)
        annotations[key] = text


class OptionsAsCode(SphinxTransform):
    """``--html`` in the argparse help text of the CLI page, as code: smart quotes would
    otherwise print an option as an en dash and a word (``–html``)."""

    default_priority = 700  # before SmartQuotes (750)
    OPTION = re.compile(r"(?<![\w-])(--?[A-Za-z][\w-]*)")

    def apply(self) -> None:
        if self.env.docname != "reference/cli":
            return
        for text in list(self.document.findall(nodes.Text)):
            if isinstance(text.parent, (nodes.literal, nodes.literal_block, nodes.FixedTextElement)):
                continue
            parts = self.OPTION.split(str(text))
            if len(parts) == 1:
                continue
            new = [nodes.literal(p, p) if k % 2 else nodes.Text(p) for k, p in enumerate(parts) if p]
            text.parent.replace(text, new)


def setup(app: Sphinx) -> dict:
    app.connect("config-inited", generate)
    app.add_transform(OptionsAsCode)
    app.connect("autodoc-process-docstring", literal_bars, priority=400)  # before napoleon (500)
    app.connect("autodoc-process-docstring", keep_original, priority=400)
    app.connect("missing-reference", unlinked_if_real, priority=900)  # after every resolver
    app.connect("autodoc-process-signature", alias_names, priority=600)  # after record_typehints
    app.connect("autodoc-process-docstring", split_shared_fields, priority=600)  # after it
    app.connect("autodoc-process-docstring", no_inline_type, priority=600)
    return {"version": "1", "parallel_read_safe": True}
