"""An OBJ's text checked before trimesh parses it, so a damaged file is told by its line in OBJ's words
("line 7: face corner '3/9' refers to texture coordinate 9; the file has 3") instead of an array error,
and the material libraries and maps it names but lacks are said."""

from __future__ import annotations

from pathlib import Path

from ..errors import DermisError

_ELEMENTS = {b"v": "vertex", b"vt": "texture coordinate", b"vn": "normal"}
_CORNER_PARTS = ("vertex", "texture coordinate", "normal")


def _numbers(fields: list[bytes]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True


def check_obj_text(path: Path, notices: list[str]) -> None:
    """Refuse what trimesh would misread or fail on without saying where; tell of missing materials."""
    counts = {"vertex": 0, "texture coordinate": 0, "normal": 0}
    for number, raw in enumerate(path.read_bytes().split(b"\n"), start=1):
        fields = raw.split(b"#", 1)[0].split()
        if not fields:
            continue
        key = fields[0]
        if key in _ELEMENTS:
            wanted = 1 if key == b"vt" else 3
            if len(fields) < wanted + 1 or not _numbers(fields[1: 4]):
                shown = raw.decode("utf-8", "replace").strip()[:60]
                raise DermisError(f"{path}: line {number}: '{shown}' is not a {_ELEMENTS[key]} (numbers expected); "
                                  "the file is corrupt")
            counts[_ELEMENTS[key]] += 1
        elif key == b"f":
            _check_face(path, number, fields[1:], counts)
        elif key == b"mtllib":
            _check_library(path, fields[1:], notices)


def _check_face(path: Path, number: int, corners: list[bytes], counts: dict) -> None:
    if len(corners) < 3:
        raise DermisError(f"{path}: line {number}: a face needs three corners or more; the file is corrupt")
    for corner in corners:
        for part, text in zip(_CORNER_PARTS, corner.split(b"/")):
            if not text:
                continue
            try:
                index = int(text)
            except ValueError:
                raise DermisError(f"{path}: line {number}: face corner '{corner.decode('utf-8', 'replace')[:30]}' "
                                  "is not made of whole numbers; the file is corrupt") from None
            if index == 0:
                raise DermisError(f"{path}: line {number} has a face index 0 (OBJ indices start at 1); "
                                  "the file is corrupt")
            have = counts[part]
            if index > have or -index > have:
                raise DermisError(f"{path}: line {number}: face corner '{corner.decode('utf-8', 'replace')[:30]}' "
                                  f"refers to {part} {index}; the file has {have} before it, so it is corrupt")


def _check_library(path: Path, names: list[bytes], notices: list[str]) -> None:
    from ..user_paths import kind_of

    for name in names:
        library = path.parent / name.decode("utf-8", "replace")
        if kind_of(library, "material library") != "file":
            notices.append(f"{path}: its material library '{library.name}' is not beside it; the mesh is read "
                           "without its maps (give them with --map or a scene file)")
            continue
        for line in library.read_text(errors="replace").splitlines():
            parts = line.split()
            if parts and parts[0].lower() == "map_kd" and len(parts) > 1:
                texture = library.parent / parts[-1]
                if kind_of(texture, "texture") != "file":
                    notices.append(f"{library}: its map_Kd '{parts[-1]}' is not beside it; the mesh is read without "
                                   "its colour map")
