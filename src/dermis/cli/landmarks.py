"""``dermis landmarks``: named 3D points snapped onto a mesh as a landmarks file (dermis.scene.landmarks)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import DermisError
from .common import SceneArg, err, guarded, notice

FAR_FROM_SURFACE = 0.05  # of the mesh's bounding diagonal: a point this far off was likely given in other units


def _mesh_of(source):
    """The mesh a mesh or scene file names (the default head for none, or a scene file without a mesh)."""
    from ..scene.loaders import load_mesh
    from ..scene.scene import SCENE_SUFFIXES
    from ..scene.scene_file import scene_file_settings

    mesh_path, uv_origin = source, None
    if source is not None and source.suffix.lower() in SCENE_SUFFIXES:
        settings = scene_file_settings(source)
        mesh_path, uv_origin = settings.get("mesh"), settings.get("uv_origin")
    if mesh_path is None:
        from ..scene.default_head import default_head

        return default_head()[0], "default head"
    notices: list[str] = []
    mesh, _ = load_mesh(mesh_path, uv_origin, notices)
    for line in notices:
        notice(line)
    return mesh, str(mesh_path)


def _snapped(source, points_path: Path):
    import numpy as np

    from ..scene.landmarks import landmark_positions, nearest_landmarks, read_points

    points = read_points(points_path)
    mesh, label = _mesh_of(source)
    found = nearest_landmarks(mesh, points)
    off = np.linalg.norm(landmark_positions(mesh, found) - np.array(list(points.values())), axis=1)
    lo, hi = mesh.bounds()
    diagonal = float(np.linalg.norm(hi - lo))
    for lm, d in zip(found, off):
        if d > FAR_FROM_SURFACE * diagonal:
            notice(f"{points_path}: '{lm.name}' lies {d:.4g} units from the mesh's surface (the mesh is "
                   f"{diagonal:.4g} across); are the points in the mesh's units?")
    return found, f"on {label}, at most {float(off.max()):.3g} units from the points"


@guarded
def landmarks(
    source: SceneArg = None,
    points: Annotated[Optional[Path], typer.Option(
        "--points", help='JSON {"name": \\[x, y, z], ...} in the mesh\'s units, each snapped to the closest point of the surface')] = None,
    out_path: Annotated[Path, typer.Option("--out", "-o", help="the landmarks file to write (JSON)")] = Path("landmarks.json"),
    default: Annotated[bool, typer.Option("--default", help="write the default head's own landmarks")] = False,
):
    """Snap named 3D points onto a mesh and write them as a landmarks file (or the default head's)."""
    from ..scene.landmarks import write_landmarks
    from ..user_paths import output_file

    output_file(out_path, "landmarks file (--out)")
    if default and (points is not None or source is not None):
        raise DermisError("--default writes the default head's own landmarks; give it without MESH_OR_SCENE and --points")
    if default:
        from ..scene.default_head_landmarks import default_head_landmarks

        found, how = default_head_landmarks(), "of the default head"
    elif points is None:
        raise DermisError("give --points POINTS.json (named 3D points to snap onto the mesh), or --default for the "
                          "default head's own landmarks")
    else:
        found, how = _snapped(source, points)
    write_landmarks(out_path, found)
    err.print(f"wrote {out_path} ({len(found)} landmarks {how})", soft_wrap=True, markup=False)
