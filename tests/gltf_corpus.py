"""Small glTF 2.0 files written byte by byte, for the loader's tests: each feature of the format once
(the same quad or grid stored another way) and each kind of damaged file once."""

from __future__ import annotations

import base64
import io
import json
import struct
from pathlib import Path

import numpy as np

COMPONENT = {np.dtype(np.int8): 5120, np.dtype(np.uint8): 5121, np.dtype(np.int16): 5122,
             np.dtype(np.uint16): 5123, np.dtype(np.uint32): 5125, np.dtype(np.float32): 5126}
TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}

# A 3x3-vertex grid on z = 0 (metres, 0.2 m a side), UVs spanning [0, 1], glTF's top-left origin
GRID_POSITIONS = np.array([[x, y, 0.0] for y in (0.1, 0.0, -0.1) for x in (-0.1, 0.0, 0.1)], np.float32)
GRID_UVS = np.array([[u, v] for v in (0.0, 0.5, 1.0) for u in (0.0, 0.5, 1.0)], np.float32)
GRID_TRIANGLES = np.array([[0, 3, 1], [1, 3, 4], [1, 4, 2], [2, 4, 5], [3, 6, 4], [4, 6, 7], [4, 7, 5], [5, 7, 8]],
                          np.uint16)


def png_bytes(color=(200, 120, 90), size=(8, 8), left=None) -> bytes:
    """A PNG of one colour; ``left``: another colour for its left half (to see where u = 0 lands)."""
    from PIL import Image

    image = Image.new("RGB", size, color)
    if left is not None:
        image.paste(left, (0, 0, size[0] // 2, size[1]))
    out = io.BytesIO()
    image.save(out, "PNG")
    return out.getvalue()


class Gltf:
    """A glTF document being written: one binary buffer, views and accessors appended to it."""

    def __init__(self):
        self.doc: dict = {"asset": {"version": "2.0", "generator": "dermis tests"}, "scene": 0,
                          "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "accessors": [], "bufferViews": [],
                          "buffers": [{"byteLength": 0}]}
        self.blob = bytearray()

    def view(self, data: bytes, stride: int | None = None) -> int:
        self.blob += b"\0" * (-len(self.blob) % 4)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride:
            view["byteStride"] = stride
        self.blob += data
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, array, normalized: bool = False, view: int | None = None, offset: int = 0,
                 stored: bool = True, **extra) -> int:
        """An accessor of ``array`` (its dtype and width), in a view of its own unless ``view`` is given;
        ``stored=False``: no bufferView at all (zeros, or sparse values in ``extra``)."""
        array = np.asarray(array)
        array = array.reshape(len(array), -1)
        accessor = {"componentType": COMPONENT[array.dtype], "count": len(array), "type": TYPE[array.shape[1]],
                    **extra}
        if stored:
            accessor["bufferView"] = self.view(np.ascontiguousarray(array).tobytes()) if view is None else view
            if offset:
                accessor["byteOffset"] = offset
        if normalized:
            accessor["normalized"] = True
        if array.dtype == np.float32 and array.shape[1] == 3:
            accessor["min"], accessor["max"] = array.min(0).tolist(), array.max(0).tolist()
        self.doc["accessors"].append(accessor)
        return len(self.doc["accessors"]) - 1

    def primitive(self, positions=GRID_POSITIONS, uvs=GRID_UVS, triangles=GRID_TRIANGLES, **fields) -> dict:
        attributes = {"POSITION": self.accessor(np.asarray(positions, np.float32))}
        if uvs is not None:
            attributes["TEXCOORD_0"] = self.accessor(np.asarray(uvs, np.float32))
        primitive = {"attributes": attributes, **fields}
        if triangles is not None:
            primitive["indices"] = self.accessor(np.asarray(triangles).reshape(-1, 1))
        return primitive

    def mesh(self, *primitives, name: str | None = None, node: dict | None = None) -> int:
        """A mesh of these primitives, and a root node drawing it (with ``node``'s fields)."""
        self.doc["meshes"].append({"primitives": list(primitives), **({"name": name} if name else {})})
        index = len(self.doc["meshes"]) - 1
        self.node({"mesh": index, **(node or {})}, root=True)
        return index

    def node(self, fields: dict, root: bool = False) -> int:
        self.doc["nodes"].append(fields)
        index = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(index)
        return index

    def texture(self, png: bytes | None = None, uri: str | None = None, embed: str = "view") -> int:
        """An image (in a bufferView, a data: URI, or a file named ``uri``) and a texture of it."""
        if uri is not None:
            image = {"uri": uri}
        elif embed == "data":
            image = {"uri": "data:image/png;base64," + base64.b64encode(png).decode()}
        else:
            image = {"bufferView": self.view(png), "mimeType": "image/png"}
        self.doc.setdefault("images", []).append(image)
        self.doc.setdefault("textures", []).append({"source": len(self.doc["images"]) - 1})
        return len(self.doc["textures"]) - 1

    def material(self, **fields) -> int:
        self.doc.setdefault("materials", []).append(fields)
        return len(self.doc["materials"]) - 1

    def write(self, path: Path, buffer: str = "glb") -> Path:
        """``buffer``: "glb" (a .glb's chunk), "file" (a .bin beside a .gltf) or "data" (a data: URI)."""
        doc = json.loads(json.dumps(self.doc))
        blob = bytes(self.blob) + b"\0" * (-len(self.blob) % 4)
        doc["buffers"][0]["byteLength"] = len(blob)
        if buffer == "glb":
            text = json.dumps(doc).encode()
            text += b" " * (-len(text) % 4)
            chunks = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + blob
            path.write_bytes(b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks)
            return path
        if buffer == "file":
            doc["buffers"][0]["uri"] = path.stem + ".bin"
            (path.parent / (path.stem + ".bin")).write_bytes(blob)
        else:
            doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        path.write_text(json.dumps(doc))
        return path


def textured_grid(color=(200, 120, 90), **material) -> Gltf:
    """The grid with a one-colour base colour texture in the .glb."""
    g = Gltf()
    texture = g.texture(png_bytes(color))
    g.mesh(g.primitive(material=g.material(pbrMetallicRoughness={"baseColorTexture": {"index": texture}}, **material)),
           name="grid")
    return g


# --- rigs: morph targets, skins, animations ------------------------------------------------------------
# A strip standing up the y axis, 0.5 m wide and 2 m high in rows of two vertices 0.5 m apart (the
# Khronos SimpleSkin tutorial's), facing +z, UVs spanning [0, 1]
STRIP_ROWS = 5
STRIP_POSITIONS = np.array([[x, 0.5 * r, 0.0] for r in range(STRIP_ROWS) for x in (-0.25, 0.25)], np.float32)
STRIP_UVS = np.array([[u, 1.0 - r / (STRIP_ROWS - 1)] for r in range(STRIP_ROWS) for u in (0.0, 1.0)], np.float32)
STRIP_TRIANGLES = np.array([t for r in range(STRIP_ROWS - 1) for t in
                            ([2 * r, 2 * r + 1, 2 * r + 3], [2 * r, 2 * r + 3, 2 * r + 2])], np.uint16)


def add_targets(g: Gltf, primitive: dict, targets: list[dict]) -> None:
    """Morph targets on a primitive: each a dict of attribute -> (n, 3) deltas (an array: float32 stored)."""
    primitive["targets"] = [{name: g.accessor(np.asarray(d, np.float32)) for name, d in t.items()} for t in targets]


def add_skin(g: Gltf, joints: list[int], inverse_binds=None) -> int:
    """A skin of these joint nodes; ``inverse_binds``: (J, 4, 4) row-major matrices (stored column-major)."""
    skin: dict = {"joints": list(joints)}
    if inverse_binds is not None:
        columns = np.asarray(inverse_binds, np.float32).transpose(0, 2, 1).reshape(len(joints), 16)
        g.doc["accessors"].append({"componentType": 5126, "count": len(joints), "type": "MAT4",
                                   "bufferView": g.view(np.ascontiguousarray(columns).tobytes())})
        skin["inverseBindMatrices"] = len(g.doc["accessors"]) - 1
    g.doc.setdefault("skins", []).append(skin)
    return len(g.doc["skins"]) - 1


def add_animation(g: Gltf, channels: list[tuple], name: str | None = None) -> int:
    """An animation; each channel (node, path, times, values (keys x width, or keys x 3 x width for
    CUBICSPLINE), interpolation), its sampler of its own."""
    samplers, targets = [], []
    for node, path, times, values, interpolation in channels:
        values = np.asarray(values, np.float32)
        width = 1 if path == "weights" else values.shape[-1]
        samplers.append({"input": g.accessor(np.asarray(times, np.float32).reshape(-1, 1)),
                         "output": g.accessor(values.reshape(-1, width)), "interpolation": interpolation})
        targets.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
    g.doc.setdefault("animations", []).append({"samplers": samplers, "channels": targets,
                                               **({"name": name} if name else {})})
    return len(g.doc["animations"]) - 1


def leaves(value, path=()):
    """Every (path, value) of a JSON document, the containers too (for fuzzing one place at a time)."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from leaves(item, path + (key,))
    elif isinstance(value, list):
        for k, item in enumerate(value):
            yield from leaves(item, path + (k,))
    if path:
        yield path, value


def refused(path, *needles) -> str:
    """Loading ``path`` stops with one line that names the file and holds each of ``needles``; that line."""
    import pytest

    from dermis.errors import DermisError
    from dermis.scene.loaders import load_mesh

    with pytest.raises(DermisError) as info:
        load_mesh(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message, message
    for needle in needles:
        assert needle in message, message
    return message
