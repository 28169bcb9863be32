"""``dermis info``: every parameter, technique, layer, preset, look and map kind, from the one table."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.markup import escape

from .common import out
from ..params import LAYERS, PARAMETERS, PIPELINES, PRESETS, SECTIONS, SHADINGS, TECHNIQUES


def info(as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False):
    """List every parameter, technique and layer, from the one parameter table."""
    from ..reference.modes import MODES
    from ..reference.scene_names import all_names
    from ..animation.expressions import BLOOD_REGIONS, WRINKLE_REGIONS
    from ..scene.default_head_expression_table import DEFAULT_EXPRESSIONS
    from ..scene.maps import MAP_KINDS

    data = {
        "parameters": [
            {"name": p.name, "default": p.default, "min": p.min, "max": p.max, "units": p.units, "doc": p.doc, "kind": p.kind,
             "section": p.section}
            for p in PARAMETERS
        ],
        "techniques": [{"name": t.name, "default": t.default, "doc": t.doc, "maps": list(t.maps), "section": t.section}
                       for t in TECHNIQUES],
        "sections": [{"name": s.name, "title": s.title} for s in SECTIONS],
        "layers": [{"name": layer.name, "doc": layer.doc} for layer in LAYERS],
        "pipelines": list(PIPELINES),
        "presets": [{"name": p.name, "rig": p.rig, "doc": p.doc, "values": p.values} for p in PRESETS],
        "shadings": [{"name": s.name, "doc": s.doc, "techniques": s.techniques} for s in SHADINGS],
        "maps": [{"kind": k.name, "color_space": k.color_space, "doc": k.doc} for k in MAP_KINDS.values()],
        "compare_modes": [{"name": m.name, "pipeline": m.pipeline, "doc": m.doc} for m in MODES],
        "canonical_scenes": all_names(),
        # the default head's (a scene file's [expressions] gives a scan's): what each folds and flushes, by region
        "expressions": [{"name": e.name, "doc": e.doc, "wrinkles": dict(zip(WRINKLE_REGIONS, e.wrinkles)),
                         "blood": dict(zip(BLOOD_REGIONS, e.blood))} for e in DEFAULT_EXPRESSIONS],
    }
    if as_json:
        out.print(json.dumps(data, indent=2), soft_wrap=True, markup=False)
        return
    # plain columns, the last (the doc) left to the terminal to wrap: a rich Table of the ~100 rows
    # took 0.8 s to lay out, twice the rest of the command
    for title, rows, columns in (
        ("parameters", data["parameters"], ("name", "section", "default", "min", "max", "units", "doc")),
        ("techniques", data["techniques"], ("name", "section", "default", "maps", "doc")),
        ("layers", data["layers"], ("name", "doc")),
        ("presets", data["presets"], ("name", "doc")),
        ("shadings", data["shadings"], ("name", "doc")),
        ("maps", data["maps"], ("kind", "color_space", "doc")),
        ("expressions (the default head's morph targets)", data["expressions"], ("name", "doc")),
        ("compare modes (dermis compare)", data["compare_modes"], ("name", "pipeline", "doc")),
    ):
        cells = [list(columns)] + [[_cell(row[c]) for c in columns] for row in rows]
        widths = [max(len(line[k]) for line in cells) for k in range(len(columns) - 1)]
        out.print(f"[bold]{title}[/]")
        for n, line in enumerate(cells):
            text = "  ".join([cell.ljust(width) for cell, width in zip(line, widths)] + [line[-1]])
            out.print(f"[dim]{escape(text)}[/]" if n == 0 else escape(text), soft_wrap=True)
        out.print()
    out.print(f"canonical scenes (dermis reference / compare): {', '.join(data['canonical_scenes'])}", soft_wrap=True)


def _cell(value) -> str:
    return ", ".join(map(str, value)) if isinstance(value, (list, tuple)) else str(value)
