"""``dermis info``: every parameter, technique, layer, preset, look and map kind, from the one table."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from .common import out
from ..params import LAYERS, PARAMETERS, PIPELINES, PRESETS, SECTIONS, SHADINGS, TECHNIQUES


def info(as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False):
    """List every parameter, technique and layer, from the one parameter table."""
    from ..reference.compare import MODES
    from ..reference.scenes import all_names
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
    }
    if as_json:
        out.print(json.dumps(data, indent=2), soft_wrap=True, markup=False)
        return
    from rich.table import Table

    for title, rows, columns in (
        ("parameters", data["parameters"], ("name", "section", "default", "min", "max", "units", "doc")),
        ("techniques", data["techniques"], ("name", "section", "default", "maps", "doc")),
        ("layers", data["layers"], ("name", "doc")),
        ("presets", data["presets"], ("name", "doc")),
        ("shadings", data["shadings"], ("name", "doc")),
        ("maps", data["maps"], ("kind", "color_space", "doc")),
        ("compare modes (dermis compare)", data["compare_modes"], ("name", "pipeline", "doc")),
    ):
        table = Table(title=title, title_justify="left")
        for c in columns:
            table.add_column(c)
        for row in rows:
            table.add_row(*(str(row[c]) for c in columns))
        out.print(table)
    out.print(f"canonical scenes (dermis reference / compare): {', '.join(data['canonical_scenes'])}", soft_wrap=True)
