"""Look files: a parameter set and its technique switches as TOML, so a look tuned in the viewer
renders the same from the command line.

    # written by the viewer's "save look": every parameter and switch, by section
    shading = "physical"        # optional: a look of params.SHADINGS first
    [params]
    specular_power = 60.0
    rim_color = [0.55, 0.68, 1.0]
    [techniques]
    rim = false

Applied over whatever came before (the defaults, a scene file's values): ``shading`` first, then
``[params]``, then ``[techniques]``. A saved look names every parameter and switch, so it renders
the same over any scene; a hand-written one may name only what it changes. Read like a scene file:
a regular UTF-8 file of at most a megabyte, every key checked, unknown keys refused, one line per
mistake naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .checked_values import boolean, table, text
from .errors import DermisError
from .params import PARAMETERS, SECTIONS, SHADING_NAMES, TECHNIQUES, ParamError, Params
from .user_toml import read_toml

LOOK_KEYS = ("shading", "params", "techniques")


@dataclass(frozen=True)
class Look:
    """What a look file says, checked."""

    source: str
    shading: str | None
    params: dict
    techniques: dict

    def apply(self, params: Params) -> None:
        """Apply the look to ``params`` in place."""
        if self.shading is not None:
            params.apply_shading(self.shading)
        for name, value in self.params.items():
            params[name] = value
        for name, on in self.techniques.items():
            params.set_technique(name, on)


def read_look(path) -> Look:
    """Read and check a look file; every value is validated against the parameter table here."""
    path = Path(path)
    data = read_toml(path, "look file")
    table(data, str(path), LOOK_KEYS)
    shading = text(data["shading"], f"{path}: shading", SHADING_NAMES) if "shading" in data else None
    values = table(data.get("params", {}), f"{path}: params")
    switches = {name: boolean(on, f"{path}: techniques.{name[:40]}")
                for name, on in table(data.get("techniques", {}), f"{path}: techniques").items()}
    look = Look(str(path), shading, dict(values), switches)
    try:
        look.apply(Params())  # every name and value checked now, not when a render is half set up
    except ParamError as exc:
        raise DermisError(f"{path}: {exc}") from None
    return look


def _toml_value(value) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(float(c)) for c in value) + "]"
    return repr(float(value))


def _by_section(entries, current: dict, value_text) -> list[str]:
    """Lines ``name = value`` of a table's entries, under a comment per section; changed values marked."""
    lines = []
    for section in SECTIONS:
        members = [e for e in entries if e.section == section.name]
        if members:
            lines.append(f"# {section.title}")
        for e in members:
            mark = "  # changed" if current[e.name] != e.default else ""
            lines.append(f"{e.name} = {value_text(current[e.name])}{mark}")
    return lines


def look_text(params: Params, comment: str = "") -> str:
    """A look file holding every parameter and switch of ``params``, grouped by the table's sections;
    values that differ from the default say so."""
    return "\n".join([
        f"# dermis look{': ' + comment if comment else ''}",
        "# every parameter and technique switch; `dermis render --look FILE`, or `look = \"FILE\"` in a scene file",
        "", "[params]", *_by_section(PARAMETERS, params.values(), _toml_value),
        "", "[techniques]", *_by_section(TECHNIQUES, params.techniques(), lambda on: "true" if on else "false"),
    ]) + "\n"


def write_look(path, params: Params, comment: str = "") -> Path:
    """Write ``params`` as a look file, atomically (no half-written file on failure)."""
    from .images import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(look_text(params, comment), encoding="utf-8")
    return path
