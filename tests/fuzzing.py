"""Structured fuzzing of every input dermis takes: scene files, meshes, maps, environments, bytes, the CLI.

The contract under test: every user mistake ends in ``dermis.errors.DermisError`` (or, until it
becomes one, ``dermis.params.ParamError``) with a one-line message. Each case ends in one outcome:

``ok``          accepted, and the render (48x32, no MSAA) is finite and not blank
``rejected``    a DermisError/ParamError with a one-line message (CLI: exit 2, one ``error:`` line)
``exception``   any other exception (CLI: a traceback, or an exit code other than 0 and 2)
``hang``        the case ran past its time limit (10 s)
``garbage``     accepted, but the rendered frame is blank (zero std, nothing covered) or holds NaN/inf
``bad-message`` rejected, but the message is empty, has a newline or is over 400 characters
``noise``       accepted or rejected, but something printed on its own (a native library's line, a raw
                Python warning) besides dermis' message

Cases are made by one generator per class, ``gen_<class>(rng, workdir) -> Case``, from a
``random.Random`` seeded with ``(class, seed, index)``: :func:`make_case` rebuilds any case exactly, so
``python scripts/fuzz.py --replay scene:0:17`` reruns it. Where the ``hypothesis`` package is installed,
:func:`case_strategy` draws the same cases as a strategy. Nothing here imports pytest.

Every accepted input is rendered: a new Renderer per case costs about 0.05 s once the shaders are in
Mesa's cache, so sampling only a fraction of renders is not worth the blind spots. Cases run in this
process under SIGALRM (main thread only) with the address space capped (4 GiB more than the process
maps when the run starts, so reading /dev/zero ends in MemoryError rather than eating the machine), in a private working folder that is the current
directory while the case runs, with ``DERMIS_CACHE`` pointed into the run's output folder.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import random
import re
import resource
import shutil
import signal
import stat
import struct
import sys
import tempfile
import time
import traceback
import warnings
import zlib
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

CLASSES = ("scene", "gltf", "obj", "image", "environment", "bytes", "cli")
OUTCOMES = ("ok", "rejected", "exception", "hang", "garbage", "bad-message", "noise")
BAD_OUTCOMES = ("exception", "hang", "garbage", "bad-message", "noise")
RENDER_SIZE = (48, 32)
CASE_TIMEOUT = 10.0
MAX_MESSAGE = 400
MEMORY_LIMIT = 4 << 30
ROOT = Path(__file__).resolve().parents[1]
LPS_GLB = ROOT.parent / "shared" / "assets" / "lee-perry-smith" / "LeePerrySmith.glb"


# --- cases and outcomes ------------------------------------------------------------------------------
@dataclass
class Case:
    """One input. ``target`` says how it is fed to dermis:

    ``scene``: ``load_scene(path, **kwargs)`` then a render; ``map``: ``load_map(kind, path, color_space)``
    then a render of the small base mesh with it; ``environment``: ``load_environment(path, 16, 8)`` then
    a render with it; ``cli``: ``CliRunner().invoke(dermis.cli.app, args)``.
    """

    target: str
    workdir: Path
    path: Path | None = None
    kind: str | None = None
    color_space: str | None = None
    args: list[str] | None = None
    kwargs: dict = field(default_factory=dict)
    labels: list[str] = field(default_factory=list)  # the mutations applied, e.g. "gltf/accessor-count"
    pipeline: str = "single-pass"
    cls: str = ""
    seed: int = 0
    index: int = 0

    @property
    def reproducer(self) -> str:
        return f"{self.cls}:{self.seed}:{self.index}"

    @property
    def label(self) -> str:
        return "+".join(self.labels) or f"{self.cls}/valid"

    def describe(self) -> str:
        lines = [f"reproducer: {self.reproducer}   (python scripts/fuzz.py --replay {self.reproducer})",
                 f"target: {self.target}", f"mutations: {self.label}"]
        if self.path is not None:
            lines.append(f"path: {_short_path(self.path, self.workdir)}")
        if self.kind:
            lines.append(f"map kind: {self.kind}, colour space: {self.color_space}")
        if self.args is not None:
            lines.append("args: " + " ".join(_shell_quote(a) for a in self.args))
        if self.kwargs:
            lines.append(f"kwargs: {self.kwargs!r}")
        if self.pipeline != "single-pass":
            lines.append(f"pipeline: {self.pipeline}")
        return "\n".join(lines)


@dataclass
class Outcome:
    kind: str
    detail: str = ""  # the message, or what was wrong with the frame
    error_type: str = ""
    where: str = ""  # the innermost frame in dermis
    origin: str = ""  # the innermost frame of all (a library's, often)
    traceback: str = ""
    seconds: float = 0.0
    rendered: bool = False

    @property
    def bad(self) -> bool:
        return self.kind in BAD_OUTCOMES


class CaseTimeout(BaseException):
    """Raised by SIGALRM; a BaseException so that dermis' and libraries' ``except Exception`` let it through."""


def _short_path(path, base=None) -> str:
    try:
        return str(Path(path).relative_to(base)) if base else str(path)
    except ValueError:
        return str(path)


def _shell_quote(text: str) -> str:
    import shlex

    return shlex.quote(text if len(text) < 120 else text[:60] + "..." + text[-20:])


def _frame_name(frame) -> str:
    filename = frame.filename.replace("\\", "/")
    for marker in ("/src/dermis/", "/site-packages/", "/lib/python3"):
        if marker in filename:
            filename = filename.split(marker, 1)[1]
            filename = ("dermis/" + filename) if marker == "/src/dermis/" else filename
            break
    return f"{filename}:{frame.lineno} {frame.name}"


def _frames(tb) -> tuple[str, str]:
    """(innermost dermis frame, innermost frame) of a traceback."""
    frames = [f for f in traceback.extract_tb(tb) if not f.filename.endswith("fuzzing.py")]  # not the harness
    dermis = [f for f in frames if "/dermis/" in f.filename.replace("\\", "/") and "/tests/" not in f.filename]
    inner = _frame_name(frames[-1]) if frames else ""
    return (_frame_name(dermis[-1]) if dermis else ""), inner


def _message_problem(message: str) -> str | None:
    if not message.strip():
        return "empty message"
    if "\n" in message.strip("\n"):
        return f"message has {message.count(chr(10)) + 1} lines"
    if len(message) > MAX_MESSAGE:
        return f"message is {len(message)} characters"
    return None


# --- small builders: the valid inputs everything is mutated from ---------------------------------------
@dataclass
class TinyMesh:
    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray  # (N, 3) float32
    uvs: np.ndarray  # (N, 2) float32, v = 0 at the bottom (OBJ's rule; glTF writers flip it)
    indices: np.ndarray  # (M, 3) uint32, counter-clockwise from outside


def tiny_mesh(rng: random.Random) -> TinyMesh:
    """A squashed, bumpy UV sphere of a few dozen triangles with a UV seam (duplicated vertices)."""
    nu, nv = rng.randint(4, 9), rng.randint(3, 6)
    scale = np.array([rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0)]) * 10 ** rng.uniform(-1, 2)
    u, v = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1))
    theta, phi = v.ravel() * np.pi, u.ravel() * 2 * np.pi
    unit = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), np.sin(theta) * np.sin(phi)], 1)
    bump = 1.0 + 0.15 * np.array([rng.uniform(-1, 1) for _ in range(len(unit))])
    positions = unit * bump[:, None] * scale
    tris = []
    for j in range(nv):
        for i in range(nu):
            a, b = j * (nu + 1) + i, j * (nu + 1) + i + 1
            c, d = a + nu + 1, b + nu + 1
            if j != 0:
                tris.append((a, b, d))
            if j != nv - 1:
                tris.append((a, d, c))
    indices = np.array(tris, np.int64)
    tri = positions[indices]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = (face * tri.mean(axis=1)).sum(axis=1) < 0
    indices[flip] = indices[flip][:, ::-1]
    normals = unit / np.maximum(np.linalg.norm(unit, axis=1, keepdims=True), 1e-9)
    uvs = np.stack([u.ravel(), 1.0 - v.ravel()], 1)
    return TinyMesh(positions.astype(np.float32), normals.astype(np.float32), uvs.astype(np.float32),
                    indices.astype(np.uint32))


def obj_lines(mesh: TinyMesh, vt: bool = True, vn: bool = True, quads: bool = False) -> list[str]:
    lines = ["# dermis fuzz"] + [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in mesh.positions]
    if vt:
        lines += [f"vt {s:.6g} {t:.6g}" for s, t in mesh.uvs]
    if vn:
        lines += [f"vn {x:.6g} {y:.6g} {z:.6g}" for x, y, z in mesh.normals]

    def ref(i):
        i += 1
        return f"{i}/{i}/{i}" if vt and vn else f"{i}/{i}" if vt else f"{i}//{i}" if vn else f"{i}"

    faces = [list(t) for t in mesh.indices]
    if quads:  # merge pairs of triangles sharing an edge into quads where they line up
        merged, k = [], 0
        while k < len(faces):
            a = faces[k]
            if k + 1 < len(faces) and a[0] == faces[k + 1][0] and a[2] == faces[k + 1][1]:
                merged.append([a[0], a[1], a[2], faces[k + 1][2]])
                k += 2
            else:
                merged.append(a)
                k += 1
        faces = merged
    lines += ["f " + " ".join(ref(i) for i in f) for f in faces]
    return lines


def image_array(rng: random.Random, w: int, h: int, channels: int = 3, dtype=np.uint8) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w]
    base = (np.sin(xx * rng.uniform(0.1, 1.0)) + np.cos(yy * rng.uniform(0.1, 1.0))) * 0.25 + 0.5
    noise = np.array([rng.random() for _ in range(min(w * h * channels, 4096))], np.float64)
    noise = np.resize(noise, (h, w, channels))
    data = np.clip(base[..., None] * 0.8 + noise * 0.2, 0, 1)
    if dtype == np.uint8:
        return np.rint(data * 255).astype(np.uint8)
    if dtype == np.uint16:
        return np.rint(data * 65535).astype(np.uint16)
    return data.astype(dtype)


def png_bytes(data: np.ndarray, mode: str | None = None) -> bytes:
    from PIL import Image

    image = Image.fromarray(data[..., 0] if data.ndim == 3 and data.shape[2] == 1 else data)
    if mode:
        image = image.convert(mode)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()


def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """(type, payload) of each chunk of a PNG (CRCs dropped)."""
    chunks, k = [], 8
    while k + 8 <= len(data):
        length = struct.unpack(">I", data[k:k + 4])[0]
        kind = data[k + 4:k + 8]
        chunks.append((kind, data[k + 8:k + 8 + length]))
        k += 12 + length
    return chunks


def png_chunk(kind: bytes, payload: bytes, crc: int | None = None) -> bytes:
    crc = zlib.crc32(kind + payload) & 0xFFFFFFFF if crc is None else crc
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", crc)


def png_from_chunks(chunks) -> bytes:
    return b"\x89PNG\r\n\x1a\n" + b"".join(png_chunk(k, p) for k, p in chunks)


def png_claiming(width: int, height: int, bit_depth: int = 8, color_type: int = 2, interlace: int = 0) -> bytes:
    """A PNG whose header claims ``width`` x ``height`` with a tiny IDAT (CRCs correct)."""
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, interlace)
    return png_from_chunks([(b"IHDR", ihdr), (b"IDAT", zlib.compress(b"\0" * 64)), (b"IEND", b"")])


def write_exr(path: Path, channels: dict, half: bool = False) -> None:
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    data = {name: np.ascontiguousarray(a, np.float16 if half and a.dtype.kind == "f" else a.dtype)
            for name, a in channels.items()}
    OpenEXR.File(header, data).write(str(path))


def write_hdr(path: Path, rgb: np.ndarray) -> bool:
    import cv2

    return bool(cv2.imwrite(str(path), np.ascontiguousarray(rgb[..., ::-1], np.float32)))


def equirect(rng: random.Random, h: int = 32) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:2 * h].astype(np.float32)
    sky = np.clip(1.0 - yy / h, 0, 1)[..., None] * np.array([0.6, 0.7, 1.0], np.float32)
    sun = np.exp(-((xx - rng.uniform(0, 2 * h)) ** 2 + (yy - rng.uniform(0, h / 2)) ** 2) / 4.0)[..., None] * 20.0
    return (sky + sun + 0.05).astype(np.float32)


# --- glTF, written by hand ----------------------------------------------------------------------------
@dataclass
class Gltf:
    doc: dict
    blob: bytearray
    layout: dict  # name -> (accessor index or None, byte offset, byte length)


def build_gltf(mesh: TinyMesh, normals: bool = True, texture: bytes | None = None, index_type: int = 5123) -> Gltf:
    blob = bytearray()
    doc: dict = {"asset": {"version": "2.0", "generator": "dermis fuzz"}, "scene": 0, "scenes": [{"nodes": [0]}],
                 "nodes": [{"mesh": 0, "name": "head"}], "meshes": [{"primitives": [{"attributes": {}, "mode": 4}]}],
                 "buffers": [{"byteLength": 0}], "bufferViews": [], "accessors": []}
    layout: dict = {}

    def view(data: bytes, target=None) -> int:
        while len(blob) % 4:
            blob.append(0)
        bv = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if target:
            bv["target"] = target
        blob.extend(data)
        doc["bufferViews"].append(bv)
        return len(doc["bufferViews"]) - 1

    def accessor(name, array: np.ndarray, component: int, kind: str, target) -> int:
        bv = view(array.tobytes(), target)
        acc = {"bufferView": bv, "componentType": component, "count": int(len(array)), "type": kind}
        if name == "POSITION":
            acc["min"] = [float(x) for x in array.min(axis=0)]
            acc["max"] = [float(x) for x in array.max(axis=0)]
        doc["accessors"].append(acc)
        layout[name] = (len(doc["accessors"]) - 1, doc["bufferViews"][bv]["byteOffset"], len(array.tobytes()))
        return len(doc["accessors"]) - 1

    prim = doc["meshes"][0]["primitives"][0]
    dtype = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32}[index_type]
    prim["indices"] = accessor("indices", mesh.indices.reshape(-1).astype(dtype), index_type, "SCALAR", 34963)
    prim["attributes"]["POSITION"] = accessor("POSITION", mesh.positions, 5126, "VEC3", 34962)
    if normals:
        prim["attributes"]["NORMAL"] = accessor("NORMAL", mesh.normals, 5126, "VEC3", 34962)
    uv = mesh.uvs.copy()
    uv[:, 1] = 1.0 - uv[:, 1]  # glTF: v = 0 at the top
    prim["attributes"]["TEXCOORD_0"] = accessor("TEXCOORD_0", uv.astype(np.float32), 5126, "VEC2", 34962)
    if texture is not None:
        bv = view(texture)
        layout["image"] = (None, doc["bufferViews"][bv]["byteOffset"], len(texture))
        doc["images"] = [{"bufferView": bv, "mimeType": "image/png"}]
        doc["samplers"] = [{"magFilter": 9729, "minFilter": 9987}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0},
                             "doubleSided": False}]
    else:  # trimesh keeps a glTF's UVs only for a primitive with a material
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.5, 1.0], "metallicFactor": 0.0}}]
    prim["material"] = 0
    while len(blob) % 4:
        blob.append(0)
    doc["buffers"][0]["byteLength"] = len(blob)
    return Gltf(doc, blob, layout)


def glb_bytes(doc: dict, blob: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob = bytes(blob) + b"\0" * (-len(blob) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(blob), b"BIN\0") + blob
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def write_gltf_file(rng: random.Random, path: Path, g: Gltf, external_bin: bool | None = None) -> Path:
    """``path`` ending .glb: one binary file; .gltf: JSON plus a .bin (or a base64 data URI)."""
    if path.suffix == ".glb":
        path.write_bytes(glb_bytes(g.doc, g.blob))
        return path
    doc = json.loads(json.dumps(g.doc))
    buffers = doc.get("buffers") if isinstance(doc.get("buffers"), list) else []
    buffer = buffers[0] if buffers and isinstance(buffers[0], dict) else {}  # a mutation may have taken them away
    if external_bin if external_bin is not None else rng.random() < 0.7:
        (path.parent / (path.stem + ".bin")).write_bytes(bytes(g.blob))
        buffer.setdefault("uri", path.stem + ".bin")
    else:
        import base64

        buffer.setdefault("uri", "data:application/octet-stream;base64," + base64.b64encode(bytes(g.blob)).decode())
    path.write_text(json.dumps(doc))
    return path


def write_tiny_mesh(rng: random.Random, folder: Path, name: str = "mesh", suffix: str | None = None,
                    mesh: TinyMesh | None = None) -> Path:
    """A valid small mesh file (.obj, .glb or .gltf) in ``folder``."""
    mesh = mesh if mesh is not None else tiny_mesh(rng)
    suffix = suffix or rng.choice([".obj", ".glb", ".gltf"])
    path = folder / f"{name}{suffix}"
    if suffix == ".obj":
        path.write_text("\n".join(obj_lines(mesh, vn=rng.random() < 0.5)) + "\n")
    else:
        texture = png_bytes(image_array(rng, 8, 8)) if rng.random() < 0.3 else None
        write_gltf_file(rng, path, build_gltf(mesh, normals=rng.random() < 0.6, texture=texture))
    return path


# --- junk values ------------------------------------------------------------------------------------
class Raw(str):
    """TOML text written as it is (a 5000-digit integer cannot pass through Python's int-to-str)."""


def junk(rng: random.Random, depth: int = 0):
    """A value of the wrong type for almost any key."""
    choices = [
        lambda: rng.choice([0, 1, -1, 7, 2 ** 31, -2 ** 63, 2 ** 64]),
        lambda: Raw("1" + "0" * 400),  # 10**400, written literally
        lambda: rng.choice([float("inf"), float("-inf"), float("nan"), 1e308, -1e308, -0.0, 5e-324, 3.4e38]),
        lambda: rng.choice(["", "abc", "front", "x" * 300, "nan", "1e400", "ü\u0301", "a\u0000b", "-1"]),
        lambda: rng.choice([True, False]),
        lambda: [] if depth > 1 else [junk(rng, depth + 1) for _ in range(rng.randint(0, 4))],
        lambda: [[1, 2], [3]] if depth > 1 else [[junk(rng, depth + 2)]],
        lambda: {} if depth > 1 else {rng.choice(["a", "path", "x", "type"]): junk(rng, depth + 1)},
    ]
    if rng.random() < 0.03:
        return Raw("9" * 5000)  # a 5000-digit integer: past Python's int-to-str limit; poisons the whole file
    return rng.choice(choices)()


# --- TOML, written by hand ------------------------------------------------------------------------------
def toml_string(text: str) -> str:
    out = ['"']
    for ch in text:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04x}")
        elif 0xD800 <= o <= 0xDFFF:
            out.append("?")
        else:
            out.append(ch)
    return "".join(out) + '"'


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else toml_string(key)


def toml_value(value) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {value!r}")


def toml_document(data: dict) -> str:
    head, tables = [], []
    for key, value in data.items():
        if isinstance(value, dict) and not isinstance(value, Raw):
            tables.append(f"\n[{toml_key(key)}]")
            tables += [f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for entry in value:
                tables.append(f"\n[[{toml_key(key)}]]")
                tables += [f"{toml_key(k)} = {toml_value(v)}" for k, v in entry.items()]
        else:
            head.append(f"{toml_key(key)} = {toml_value(value)}")
    return "\n".join(head + tables) + "\n"


# --- byte-level mutation ------------------------------------------------------------------------------
INTERESTING = [b"\x00", b"\xff", b"\x7f", b"\x80", b"\xff\xff\xff\xff", b"\x00\x00\x00\x80", b"\xff\xff\xff\x7f",
               b"\x00\x00\x80\x7f", b"\x00\x00\xc0\x7f", b"\x00\x00\x00\x00", b"\xde\xad\xbe\xef", b"\"", b"{", b"]"]


def mutate_bytes(rng: random.Random, data: bytes, ops: int = 0) -> tuple[bytes, list[str]]:
    data = bytearray(data)
    labels = []
    for _ in range(ops or rng.choice([1, 1, 1, 2, 3])):
        if not data:
            data.extend(rng.choice(INTERESTING))
            continue
        n = len(data)
        at = rng.randrange(min(n, 64)) if rng.random() < 0.5 else rng.randrange(n)
        op = rng.choice(["flip", "flip", "set", "insert", "delete", "truncate", "duplicate", "zero"])
        labels.append(op)
        if op == "flip":
            for _ in range(rng.randint(1, 8)):
                k = rng.randrange(n) if rng.random() < 0.7 else rng.randrange(min(n, 64))
                data[k] ^= 1 << rng.randrange(8)
        elif op == "set":
            value = rng.choice(INTERESTING)
            data[at:at + len(value)] = value
        elif op == "insert":
            data[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
        elif op == "delete":
            del data[at:at + rng.randint(1, max(1, n // 8))]
        elif op == "truncate":
            del data[rng.randrange(n):]
        elif op == "duplicate":
            start = rng.randrange(n)
            piece = data[start:start + rng.randint(1, 256)]
            data[at:at] = piece * rng.randint(1, 4)
        else:
            data[at:at + rng.randint(1, 64)] = b"\0" * min(64, n - at)
    return bytes(data), labels


# --- the generators ------------------------------------------------------------------------------------
MAP_FILE_KINDS = ("color", "normal", "height", "specular", "roughness", "ao", "sss", "ear-mask", "nose-mask",
                  "normal-blurred", "color-saturated", "perspiration")


def _dermis_names():
    from dermis.params import PARAMETERS, PRESET_NAMES, TECHNIQUES

    return PARAMETERS, TECHNIQUES, PRESET_NAMES


def _valid_scene(rng: random.Random, workdir: Path) -> dict:
    from dermis.scene.camera import VIEW_DIRECTIONS

    parameters, techniques, _ = _dermis_names()
    data: dict = {}
    mesh, radius = tiny_mesh(rng), 1.0
    if rng.random() < 0.9:
        data["mesh"] = write_tiny_mesh(rng, workdir, mesh=mesh).name
        radius = float(np.linalg.norm(mesh.positions, axis=1).max())
    if rng.random() < 0.4:
        data["uv_origin"] = rng.choice(["top-left", "bottom-left"])
    if rng.random() < 0.4:
        data["units_per_meter"] = round(10 ** rng.uniform(-2, 3), 4)
    if rng.random() < 0.2:
        data["double_sided"] = rng.random() < 0.5
    if rng.random() < 0.15:
        if rng.random() < 0.5:
            write_hdr(workdir / "env.hdr", equirect(rng, 16))
            data["environment"] = "env.hdr"
        else:
            _copy_tree(base_environment_folder(), workdir / "env")
            data["environment"] = "env"
    if rng.random() < 0.5:
        maps = {}
        for kind in rng.sample(MAP_FILE_KINDS, rng.randint(1, 3)):
            name = f"{kind}.png"
            (workdir / name).write_bytes(png_bytes(image_array(rng, rng.choice([4, 8, 16]), rng.choice([4, 8]),
                                                               rng.choice([1, 3, 4]))))
            maps[kind] = name if rng.random() < 0.6 else {"path": name, "color_space": rng.choice(["srgb", "linear"])}
        data["maps"] = maps
    if rng.random() < 0.5:
        camera = {"view": rng.choice(list(VIEW_DIRECTIONS))}
        if rng.random() < 0.5:
            camera["fov"] = round(rng.uniform(5, 120), 2)
        if rng.random() < 0.2:  # looking at the mesh from outside it, close enough to cover pixels
            direction = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.choice([-1.0, 1.0])])
            direction /= np.linalg.norm(direction)
            camera["target"] = [0.0, 0.0, 0.0]
            camera["position"] = [round(float(x), 4) for x in direction * radius * rng.uniform(2.5, 6.0)]
        data["camera"] = camera
    if rng.random() < 0.5:
        lights = []
        for _ in range(rng.randint(1, 3)):
            kind = rng.choice(["directional", "point"])
            light = {"type": kind}
            light["position" if kind == "point" else "direction"] = [round(rng.uniform(-5, 5), 3) or 1.0 for _ in range(3)]
            if rng.random() < 0.5:
                light["color"] = [round(rng.random(), 3) for _ in range(3)]
            if rng.random() < 0.5:
                light["intensity"] = round(rng.uniform(0, 5), 3)
            if rng.random() < 0.3:
                light["shadows"] = rng.random() < 0.5
            if rng.random() < 0.3:
                light["space"] = rng.choice(["world", "camera"])
            lights.append(light)
        data["lights"] = lights
    if rng.random() < 0.5:
        params = {}
        for p in rng.sample(parameters, rng.randint(1, 4)):
            if p.per_channel:
                params[p.name] = [round(rng.uniform(p.min, p.max), 3) for _ in range(3)]
            else:
                params[p.name] = round(rng.uniform(p.min, p.max), 4)
        data["params"] = params
    if rng.random() < 0.4:
        data["techniques"] = {t.name: rng.random() < 0.5 for t in rng.sample(techniques, rng.randint(1, 4))}
    return data


def _scene_perturb(rng: random.Random, data: dict, workdir: Path) -> str:
    """Change the scene dict in place; returns the mutation's label."""
    parameters, techniques, _ = _dermis_names()
    keys = ["mesh", "uv_origin", "units_per_meter", "double_sided", "environment", "maps", "camera", "lights",
            "params", "techniques", "look"]
    what = rng.choice(["wrong-type", "wrong-type", "wrong-type-nested", "wrong-type-nested", "unknown-key",
                       "long-path", "missing-file", "mesh-is-dir", "null-byte", "camera-degenerate", "param-edge",
                       "light-edge", "map-is-dir", "bad-color-space", "look-file"])
    if what == "look-file":  # a look file the scene names (dermis.look): its own tables perturbed
        look: dict = {}
        choice = rng.choice(["params", "techniques", "shading", "unknown", "missing", "not-toml"])
        if choice == "params":
            p = rng.choice(parameters)
            look["params"] = {p.name: rng.choice([junk(rng), p.max + 1.0, float("nan"), [0.5, 0.5]])}
        elif choice == "techniques":
            look["techniques"] = {rng.choice(techniques).name: junk(rng)}
        elif choice == "shading":
            look["shading"] = rng.choice(["glossy", "", junk(rng)])
        elif choice == "unknown":
            look[rng.choice(["colour", "lights", "mesh"])] = 1
        if choice == "not-toml":
            (workdir / "look.toml").write_bytes(rng.choice([b"[params\n", b"\xff\xfe", b"x = = 1\n"]))
        elif choice != "missing":
            (workdir / "look.toml").write_text(toml_document(look))
        data["look"] = "look.toml"
        return f"scene/look-{choice}"
    if what == "wrong-type":
        data[rng.choice(keys)] = junk(rng)
    elif what == "wrong-type-nested":
        table = rng.choice(["maps", "camera", "lights", "params", "techniques"])
        if table == "maps":
            kind = rng.choice(MAP_FILE_KINDS)
            entry = rng.choice([junk(rng), {"path": junk(rng)}, {"path": "x.png", "color_space": junk(rng)}])
            data.setdefault("maps", {})
            if isinstance(data["maps"], dict):
                data["maps"][kind] = entry
        elif table == "camera":
            data["camera"] = {rng.choice(["view", "fov", "position", "target"]): junk(rng)}
        elif table == "lights":
            light = {"type": "directional", "direction": [1.0, 1.0, 1.0]}
            light[rng.choice(["type", "direction", "position", "color", "intensity", "shadows", "space"])] = junk(rng)
            data["lights"] = [light]
        elif table == "params":
            p = rng.choice(parameters)
            data["params"] = {p.name: junk(rng)}
        else:
            data["techniques"] = {rng.choice(techniques).name: junk(rng)}
        what += f"-{table}"
    elif what == "unknown-key":
        where = rng.choice(["top", "camera", "lights", "maps", "params", "techniques"])
        name = rng.choice(["colour", "specular_pwr", "fov_y", "type2", "", " ", "ü", "mesh.x"])
        if where == "top":
            data[name or "x"] = 1
        elif where == "lights":
            data["lights"] = [{"type": "directional", "direction": [0.0, 1.0, 0.0], name: 1}]
        else:
            table = data.get(where) if isinstance(data.get(where), dict) else {}
            table[name] = "x.png" if where == "maps" else 1
            data[where] = table
        what += f"-{where}"
    elif what == "long-path":
        key = rng.choice(["mesh", "environment", "maps"])
        name = "a" * rng.choice([256, 300, 5000]) + rng.choice([".obj", ".png", ".hdr"])
        if key == "maps":
            data["maps"] = {"color": name}
        else:
            data[key] = name
        what += f"-{key}"
    elif what == "missing-file":
        key = rng.choice(["mesh", "environment", "maps"])
        name = rng.choice(["missing.glb", "missing.obj", "sub/missing.png", "missing.hdr", "missing"])
        if key == "maps":
            data["maps"] = {rng.choice(MAP_FILE_KINDS): name}
        else:
            data[key] = name
        what += f"-{key}"
    elif what == "mesh-is-dir":
        (workdir / "folder.obj").mkdir(exist_ok=True)
        data["mesh"] = rng.choice(["folder.obj", ".", ""])
    elif what == "map-is-dir":
        (workdir / "folder.png").mkdir(exist_ok=True)
        data["maps"] = {rng.choice(MAP_FILE_KINDS): rng.choice(["folder.png", ".", ""])}
    elif what == "null-byte":
        data[rng.choice(["mesh", "environment"])] = "a\u0000b.obj"
    elif what == "camera-degenerate":
        data["camera"] = rng.choice([
            {"position": [0.0, 0.0, 0.0], "target": [0.0, 0.0, 0.0]},
            {"position": [1e308, 1e308, 1e308]},
            {"position": [float("nan"), 0.0, 1.0]},
            {"target": [float("inf"), 0.0, 0.0]},
            {"position": [0.0, 5.0, 0.0], "target": [0.0, 0.0, 0.0]},
            {"fov": rng.choice([1.0, 170.0, 0.999, 170.001, -0.0, 1e-300])},
            {"position": [1e-30, 0.0, 0.0], "target": [0.0, 0.0, 0.0]},
        ])
    elif what == "param-edge":
        p = rng.choice(parameters)
        edge = rng.choice([p.min, p.max, p.min - 1e-9, p.max + 1e-9, float("nan"), float("inf"), -float("inf"),
                           Raw("1" + "0" * 400), 5e-324, -0.0])
        value = [edge, 0.5, 0.5] if p.per_channel and rng.random() < 0.7 else edge
        if p.per_channel and rng.random() < 0.3:
            value = rng.choice([[0.5], [0.5, 0.5, 0.5, 0.5], "abc", {"r": 1}])
        data["params"] = {p.name: value}
    elif what == "light-edge":
        light = rng.choice([
            {"type": "directional", "direction": [0.0, 0.0, 0.0]},
            {"type": "directional", "direction": [1e-300, 0.0, 0.0]},
            {"type": "directional", "direction": [1.0, 1.0, 1.0], "intensity": 1e6},
            {"type": "point", "position": [0.0, 0.0, 0.0], "intensity": 1e6},
            {"type": "point", "position": [1e308, 0.0, 0.0]},
            {"type": "spot", "direction": [0.0, 1.0, 0.0]},
            {"type": "point", "direction": [0.0, 1.0, 0.0]},
            {"type": "directional", "direction": [1.0, 0.0], "color": [1.0, 1.0, 1.0]},
            {"type": "directional", "direction": [1.0, 1.0, 1.0], "color": [1e38, 1e38, 1e38]},
            {"type": "directional", "direction": [1.0, 1.0, 1.0], "space": "object"},
        ])
        data["lights"] = rng.choice([[light]] * 8 + [[light] * 5, []])
    elif what == "bad-color-space":
        data["maps"] = {rng.choice(MAP_FILE_KINDS): {"path": "x.png", "color_space": rng.choice(["sRGB", "", "rec709"])}}
        (workdir / "x.png").write_bytes(png_bytes(image_array(rng, 4, 4)))
    return f"scene/{what}"


def gen_scene(rng: random.Random, workdir: Path) -> Case:
    """A scene file: valid-ish, then perturbed (types, keys, paths, nesting, encoding, special files)."""
    data = _valid_scene(rng, workdir)
    labels = []
    special = rng.random()
    path = workdir / "scene.toml"
    if special < 0.06:  # the scene "file" is not a file
        kind = rng.choice(["fifo", "dev-zero", "dev-urandom", "directory", "long-name", "dangling-symlink"])
        labels.append(f"scene/special-{kind}")
        if kind == "fifo":
            os.mkfifo(path)
        elif kind == "dev-zero":
            path.symlink_to("/dev/zero")
        elif kind == "dev-urandom":
            path.symlink_to("/dev/urandom")
        elif kind == "directory":
            path.mkdir()
        elif kind == "long-name":
            path = workdir / ("s" * 300 + ".toml")
        else:
            path.symlink_to(workdir / "nowhere.toml")
        return Case("scene", workdir, path, labels=labels)
    for _ in range(rng.choice([0, 0, 1, 1, 1, 1, 2, 3])):
        try:
            labels.append(_scene_perturb(rng, data, workdir))
        except (KeyError, TypeError, IndexError, AttributeError, ValueError):
            labels.append("scene/skipped")
    text = toml_document(data).encode()
    raw = rng.random()
    if raw < 0.06:
        depth = rng.choice([100, 1000, 3000, 20000])
        text += (b"deep = " + b"[" * depth + b"]" * depth + b"\n")
        labels.append(f"scene/deep-array-{depth}")
    elif raw < 0.09:
        depth = rng.choice([100, 1000, 3000])
        text += b"[params]\n" if b"[params]" not in text else b""
        text = b"deep = " + b"{a = " * depth + b"1" + b"}" * depth + b"\n" + text
        labels.append(f"scene/deep-inline-table-{depth}")
    elif raw < 0.11:
        text = b"[" * rng.choice([3, 1000, 5000]) + b"\n" + text
        labels.append("scene/deep-table-header")
    elif raw < 0.15:
        at = rng.randrange(len(text) + 1)
        text = text[:at] + rng.choice([b"\xff\xfe", b"\xc3", b"\x80\x80", b"\xed\xa0\x80", b"\x00"]) + text[at:]
        labels.append("scene/non-utf8")
    elif raw < 0.18:
        text, ops = mutate_bytes(rng, text)
        labels.append("scene/bytes-" + "-".join(ops))
    path.write_bytes(text)
    kwargs = {}
    if rng.random() < 0.1:
        key = rng.choice(["uv_origin", "units_per_meter", "view", "preset", "environment"])
        kwargs[key] = rng.choice({
            "uv_origin": ["top-left", "bottom-left", "middle", ""],
            "units_per_meter": [1.0, 0.0, -1.0, float("nan"), float("inf"), 1e308],
            "view": ["front", "left", "top", ""],
            "preset": ["backlit", "outdoor", "studio", ""],
            "environment": ["missing.hdr", "."],
        }[key])
        labels.append(f"scene/kwarg-{key}")
    return Case("scene", workdir, path, kwargs=kwargs, labels=labels,
                pipeline="texture-space" if rng.random() < 0.15 else "single-pass")


def _gltf_mutations(rng: random.Random, g: Gltf, folder: Path) -> str:
    doc, blob, layout = g.doc, g.blob, g.layout
    prim = doc["meshes"][0]["primitives"][0]
    attr = rng.choice([k for k in layout if k != "image"])
    acc_index = layout[attr][0]
    acc = doc["accessors"][acc_index]

    def floats(name, fn):
        _, offset, length = layout[name]
        values = np.frombuffer(bytes(blob[offset:offset + length]), np.float32).copy()
        values = fn(values.reshape(-1, 3 if name != "TEXCOORD_0" else 2))
        blob[offset:offset + length] = np.ascontiguousarray(values, np.float32).tobytes()

    what = rng.choice(["accessor-count", "component-type", "accessor-type", "bufferview-range", "accessor-offset",
                       "buffer-length", "node-scale-zero", "node-matrix", "node-translation-huge", "node-rotation",
                       "base-color-texture-int", "texture-index", "texture-source", "image-missing", "image-damaged",
                       "image-mime", "positions-huge", "positions-nan", "positions-one-point", "positions-flat",
                       "uv-nan", "uv-huge", "normals-bad", "indices-range", "indices-degenerate", "no-texcoord",
                       "primitive-mode", "no-indices", "remove-key", "wrong-type", "scene-index", "node-cycle",
                       "asset-version", "extensions-required", "texcoord-vec3", "sparse", "byte-stride", "many-nodes",
                       "no-material"])
    if what == "accessor-count":
        acc["count"] = rng.choice([0, -1, acc["count"] + 1, acc["count"] - 1, acc["count"] * 1000, 2 ** 31, 10 ** 12,
                                   1.5, "3", None])
    elif what == "component-type":
        acc["componentType"] = rng.choice([5120, 5121, 5122, 5123, 5124, 5125, 5126, 0, 9999, "FLOAT"])
    elif what == "accessor-type":
        acc["type"] = rng.choice(["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4", "BOGUS", 3])
    elif what == "bufferview-range":
        bv = doc["bufferViews"][acc["bufferView"]]
        key = rng.choice(["byteOffset", "byteLength"])
        bv[key] = rng.choice([len(blob) + rng.randint(0, 64), 2 ** 40, -4, bv[key] + 4, 0])
    elif what == "accessor-offset":
        acc["byteOffset"] = rng.choice([1, 2, 3, len(blob), 2 ** 33, -8])
    elif what == "buffer-length":
        doc["buffers"][0]["byteLength"] = rng.choice([0, 1, len(blob) - 4, len(blob) * 100, 2 ** 50, -1])
    elif what == "node-scale-zero":
        doc["nodes"][0]["scale"] = rng.choice([[0, 0, 0], [1, 0, 1], [1e-30, 1e-30, 1e-30], [-1, 1, 1]])
    elif what == "node-matrix":
        doc["nodes"][0]["matrix"] = rng.choice([
            [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0],  # last row (column-major: w column) zero
            [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1][:15],
            [0] * 16,
            [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1e300, 0, 0, 1],
            [float("nan")] * 16,
            [1, 0, 0, 2, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],  # a projective row
        ])
    elif what == "node-translation-huge":
        doc["nodes"][0]["translation"] = rng.choice([[1e300, 0, 0], [3e38, 3e38, 3e38], [float("inf"), 0, 0]])
    elif what == "node-rotation":
        doc["nodes"][0]["rotation"] = rng.choice([[0, 0, 0, 0], [float("nan"), 0, 0, 1], [1, 1, 1, 1], [0, 0, 1]])
    elif what == "base-color-texture-int":
        doc.setdefault("materials", [{}])
        doc["materials"][0].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = rng.choice([2, "0", [0], None])
        prim["material"] = 0
    elif what == "texture-index":
        doc.setdefault("materials", [{}])
        doc["materials"][0].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = {"index": rng.choice([1, 99, -1])}
        prim["material"] = 0
    elif what == "texture-source":
        doc["textures"] = [{"source": rng.choice([0, 7, -1, None])}]
        doc.setdefault("materials", [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])
        prim["material"] = rng.choice([0, 5, -1])
    elif what == "image-missing":
        doc["images"] = [{"uri": rng.choice(["missing.png", "folder", "data:image/png;base64,!!!!", "../../etc/passwd"])}]
        (folder / "folder").mkdir(exist_ok=True)
        doc["textures"] = [{"source": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        prim["material"] = 0
    elif what == "image-damaged":
        if "image" not in layout:
            texture = png_bytes(image_array(rng, 8, 8))
            while len(blob) % 4:
                blob.append(0)
            layout["image"] = (None, len(blob), len(texture))
            blob.extend(texture)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": layout["image"][1], "byteLength": len(texture)})
            doc["images"] = [{"bufferView": len(doc["bufferViews"]) - 1, "mimeType": "image/png"}]
            doc["textures"] = [{"source": 0}]
            doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
            prim["material"] = 0
            doc["buffers"][0]["byteLength"] = len(blob)
        _, offset, length = layout["image"]
        damaged, ops = mutate_bytes(rng, bytes(blob[offset:offset + length]))
        damaged = (damaged + b"\0" * length)[:length]
        blob[offset:offset + length] = damaged
        what += "-" + "-".join(ops)
    elif what == "image-mime":
        if "images" in doc:
            doc["images"][0]["mimeType"] = rng.choice(["image/jpeg", "text/plain", "", 5])
    elif what == "positions-huge":
        value = rng.choice([1e300, 3e38, -3.4e38, 1e20])
        floats("POSITION", lambda p: np.where(np.arange(len(p))[:, None] % 2 == 0, np.float32(value) if value < 3.5e38 else np.inf, p))
        what += f"-{value:g}"
    elif what == "positions-nan":
        floats("POSITION", lambda p: np.where(np.arange(len(p))[:, None] == 0, np.nan, p))
    elif what == "positions-one-point":
        floats("POSITION", lambda p: np.zeros_like(p) + p[0])
    elif what == "positions-flat":
        floats("POSITION", lambda p: p * np.array([1.0, 1.0, 0.0], np.float32))
    elif what == "uv-nan":
        floats("TEXCOORD_0", lambda t: np.where(np.arange(len(t))[:, None] == 1, np.nan, t))
    elif what == "uv-huge":
        floats("TEXCOORD_0", lambda t: t * np.float32(rng.choice([1e30, 3e38, -1e10])))
    elif what == "normals-bad":
        if "NORMAL" in layout:
            floats("NORMAL", lambda n: n * np.float32(rng.choice([0.0, np.nan, np.inf, 1e30])))
    elif what == "indices-range":
        _, offset, length = layout["indices"]
        count = doc["accessors"][layout["POSITION"][0]]["count"]
        dtype = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32}[doc["accessors"][layout["indices"][0]]["componentType"]]
        values = np.frombuffer(bytes(blob[offset:offset + length]), dtype).copy()
        values[rng.randrange(len(values))] = min(np.iinfo(dtype).max, count + rng.choice([0, 1, 1000, 10 ** 9]))
        blob[offset:offset + length] = values.tobytes()
    elif what == "indices-degenerate":
        _, offset, length = layout["indices"]
        blob[offset:offset + length] = b"\0" * length
    elif what == "no-texcoord":
        prim["attributes"].pop("TEXCOORD_0", None)
    elif what == "primitive-mode":
        prim["mode"] = rng.choice([0, 1, 2, 3, 5, 6, 7, -1])
    elif what == "no-indices":
        prim.pop("indices", None)
    elif what == "remove-key":
        target = rng.choice([(doc, "asset"), (doc, "accessors"), (doc, "bufferViews"), (doc, "buffers"),
                             (doc, "meshes"), (doc, "nodes"), (doc, "scenes"), (prim, "attributes"),
                             (acc, "componentType"), (acc, "count"), (acc, "type"),
                             (doc["bufferViews"][0], "byteLength"), (doc["buffers"][0], "byteLength")])
        target[0].pop(target[1], None)
        what += f"-{target[1]}"
    elif what == "wrong-type":
        container, key = rng.choice([(doc, "meshes"), (doc, "nodes"), (doc, "accessors"), (prim, "attributes"),
                                     (prim, "indices"), (acc, "bufferView"), (doc["nodes"][0], "mesh"),
                                     (doc["scenes"][0], "nodes"), (doc, "scene"), (acc, "min"), (acc, "max")])
        value = junk(rng)
        container[key] = int(str(value)[:30]) if isinstance(value, Raw) else value
        what += f"-{key}"
    elif what == "scene-index":
        doc["scene"] = rng.choice([1, 5, -1])
    elif what == "node-cycle":
        doc["nodes"][0]["children"] = [0]
    elif what == "asset-version":
        doc["asset"]["version"] = rng.choice(["1.0", "3.0", "", 2])
    elif what == "extensions-required":
        doc["extensionsRequired"] = rng.choice([["KHR_draco_mesh_compression"], ["EXT_meshopt_compression"], ["X"]])
        doc["extensionsUsed"] = doc["extensionsRequired"]
    elif what == "texcoord-vec3":
        prim["attributes"]["TEXCOORD_0"] = prim["attributes"]["POSITION"]
    elif what == "sparse":
        acc["sparse"] = {"count": 1, "indices": {"bufferView": 0, "componentType": 5123},
                         "values": {"bufferView": rng.choice([0, 1, 50])}}
    elif what == "byte-stride":
        doc["bufferViews"][acc["bufferView"]]["byteStride"] = rng.choice([0, 1, 3, 4, 252, 256])
    elif what == "no-material":  # UVs present, no material: trimesh drops the UVs
        prim.pop("material", None)
        doc.pop("materials", None)
    elif what == "many-nodes":
        n = rng.choice([2, 50, 500])
        doc["nodes"] = [{"mesh": 0, "translation": [i * 0.01, 0, 0]} for i in range(n)]
        doc["scenes"][0]["nodes"] = list(range(n))
        what += f"-{n}"
    return f"gltf/{what}"


def gen_gltf(rng: random.Random, workdir: Path) -> Case:
    """A small .glb or .gltf (+ .bin) with UVs and maybe an embedded texture, mutated structurally."""
    mesh = tiny_mesh(rng)
    texture = png_bytes(image_array(rng, 8, 8, rng.choice([3, 4]))) if rng.random() < 0.5 else None
    g = build_gltf(mesh, normals=rng.random() < 0.6, texture=texture, index_type=rng.choice([5123, 5125]))
    labels = []
    for _ in range(rng.choice([0, 1, 1, 1, 1, 2, 2, 3])):
        try:
            labels.append(_gltf_mutations(rng, g, workdir))
        except (KeyError, TypeError, IndexError, AttributeError, ValueError):
            labels.append("gltf/skipped")  # an earlier mutation took away what this one changes
    path = write_gltf_file(rng, workdir / ("mesh" + rng.choice([".glb", ".glb", ".gltf"])), g)
    kwargs = {"uv_origin": rng.choice(["top-left", "bottom-left"])} if rng.random() < 0.2 else {}
    return Case("scene", workdir, path, kwargs=kwargs, labels=labels)


def gen_obj(rng: random.Random, workdir: Path) -> Case:
    """OBJ text, valid then mutated (vt arity, face indices, NaN, duplicates, garbage, a damaged .mtl texture)."""
    mesh = tiny_mesh(rng)
    has_vt, has_vn = rng.random() < 0.95, rng.random() < 0.5
    lines = obj_lines(mesh, vt=has_vt, vn=has_vn, quads=rng.random() < 0.3)
    labels = [] if has_vt else ["obj/no-vt"]
    nv = len(mesh.positions)
    for _ in range(rng.choice([0, 1, 1, 1, 2, 2, 3])):
        face_rows = [i for i, line in enumerate(lines) if line.startswith("f ")]
        v_rows = [i for i, line in enumerate(lines) if line.startswith("v ")]
        vt_rows = [i for i, line in enumerate(lines) if line.startswith("vt ")]
        what = rng.choice(["vt-one-coord", "vt-three-coords", "face-index-zero", "face-negative-past-start",
                           "face-missing-vt", "face-missing-v", "coord-huge", "coord-nan", "all-identical",
                           "no-vt", "ngon", "two-vertex-face", "garbage-line", "mtl-damaged-texture",
                           "mtl-missing", "crlf", "non-utf8", "empty", "no-faces", "vertex-colors", "long-line",
                           "uv-nan", "float32-overflow", "mixed-refs"])
        labels.append(f"obj/{what}")
        if what == "vt-one-coord" and vt_rows:
            lines[rng.choice(vt_rows)] = "vt 0.5"
        elif what == "vt-three-coords" and vt_rows:
            for i in vt_rows:
                lines[i] += " 0.25"
        elif what == "face-index-zero" and face_rows:
            lines[rng.choice(face_rows)] = "f 0/0 1/1 2/2" if has_vt else "f 0 1 2"
        elif what == "face-negative-past-start" and face_rows:
            k = -(nv + rng.choice([1, 100, 10 ** 6]))
            lines[rng.choice(face_rows)] = f"f {k}/{k} -1/-1 -2/-2" if has_vt else f"f {k} -1 -2"
        elif what == "face-missing-vt" and face_rows:
            lines[rng.choice(face_rows)] = f"f 1/{nv + 50} 2/2 3/3"
        elif what == "face-missing-v" and face_rows:
            lines[rng.choice(face_rows)] = f"f {nv + 1}/1 2/2 3/3" if has_vt else f"f {nv + 1} 2 3"
        elif what == "coord-huge" and v_rows:
            lines[rng.choice(v_rows)] = f"v {rng.choice(['1e300', '-1e308', '1e39', '3e38'])} 0 0"
        elif what == "float32-overflow" and v_rows:
            for i in v_rows[::2]:
                lines[i] = "v 1e39 1e39 1e39"
        elif what == "coord-nan" and v_rows:
            lines[rng.choice(v_rows)] = f"v {rng.choice(['nan', 'inf', '-inf', 'NaN'])} 0 0"
        elif what == "uv-nan" and vt_rows:
            lines[rng.choice(vt_rows)] = "vt nan inf"
        elif what == "all-identical":
            for i in v_rows:
                lines[i] = "v 1 2 3"
        elif what == "no-vt":
            lines = [line for line in lines if not line.startswith("vt ")]
            lines = [re.sub(r"(\d+)/\d+/(\d+)", r"\1//\2", line) if line.startswith("f ") else
                     re.sub(r"(\d+)/\d+", r"\1", line) if line.startswith("f ") else line for line in lines]
        elif what == "ngon" and face_rows:
            lines.append("f " + " ".join(f"{i}/{i}" if has_vt else f"{i}" for i in range(1, min(nv, 40) + 1)))
        elif what == "two-vertex-face":
            lines.append(rng.choice(["f 1/1 2/2", "f 1", "f", "f 1/1/1 1/1/1 1/1/1"]))
        elif what == "garbage-line":
            lines.insert(rng.randrange(len(lines) + 1), rng.choice([
                "v a b c", "vt x y", "f a/b c/d e/f", "usemtl nothing", "o", "g", "s off", "l 1 2", "p 1",
                "vn 0 0", "\\", "#" * 10000, "v 1 2", "f 1//x 2//y 3//z", "call x.obj", "mtllib", "\t\t",
                "v 0 0 0 0 0 0 0 0 0 0", "f 1/1/1/1 2/2/2/2 3/3/3/3"]))
        elif what in ("mtl-damaged-texture", "mtl-missing"):
            lines.insert(0, "mtllib skin.mtl")
            lines.insert(1 + len(v_rows), "usemtl skin")
            if what == "mtl-damaged-texture":
                tex = png_bytes(image_array(rng, 8, 8))
                tex, ops = mutate_bytes(rng, tex)
                (workdir / "skin.png").write_bytes(tex)
                (workdir / "skin.mtl").write_text("newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n"
                                                  + rng.choice(["", "map_Bump skin.png\n", "map_Kd missing.jpg\n"]))
        elif what == "crlf":
            lines = [line + "\r" for line in lines]
        elif what == "empty":
            lines = []
        elif what == "no-faces":
            lines = [line for line in lines if not line.startswith("f ")]
        elif what == "vertex-colors":
            lines = [line + " 1 0 0" if line.startswith("v ") else line for line in lines]
        elif what == "long-line" and face_rows:
            lines[rng.choice(face_rows)] += " " + " ".join(["1/1"] * 5000)
        elif what == "mixed-refs" and face_rows:
            lines[rng.choice(face_rows)] = "f 1 2/2 3//3" if has_vt else "f 1 2/2 3//3"
    text = ("\n".join(lines) + "\n").encode()
    if "obj/non-utf8" in labels:
        at = rng.randrange(len(text) + 1)
        text = text[:at] + b"\xff\xfe\x80" + text[at:]
    path = workdir / "mesh.obj"
    path.write_bytes(text)
    kwargs = {"uv_origin": rng.choice(["top-left", "bottom-left"])} if rng.random() < 0.2 else {}
    return Case("scene", workdir, path, kwargs=kwargs, labels=labels)


IMAGE_FORMATS = ("png8", "png-rgba", "png-grey", "png-la", "png16", "png-palette", "png-1bit", "jpeg", "jpeg-grey",
                 "jpeg-cmyk", "tiff", "tiff-float", "tiff-16", "bmp", "tga", "webp", "dds", "gif", "exr", "exr-half",
                 "exr-grey", "exr-odd-channels")


def _image_file(rng: random.Random, folder: Path, fmt: str, w: int, h: int) -> Path:
    from PIL import Image

    if fmt.startswith("exr"):
        path = folder / "map.exr"
        if fmt == "exr-grey":
            write_exr(path, {"Y": image_array(rng, w, h, 1, np.float32)[..., 0]})
        elif fmt == "exr-odd-channels":
            channels = rng.choice([["Z"], ["R", "G"], ["A"], ["depth", "mask"], ["R", "G", "B", "A", "Z"]])
            write_exr(path, {c: image_array(rng, w, h, 1, np.float32)[..., 0] for c in channels})
        else:
            data = image_array(rng, w, h, rng.choice([3, 4]), np.float32) * rng.choice([1.0, 1.0, 10.0, 1e4])
            write_exr(path, {"RGB" if data.shape[2] == 3 else "RGBA": data}, half=fmt == "exr-half")
        return path
    rgb = image_array(rng, w, h, 3)
    save = {"format": None}
    if fmt == "png8":
        image, suffix = Image.fromarray(rgb), ".png"
    elif fmt == "png-rgba":
        image, suffix = Image.fromarray(image_array(rng, w, h, 4)), ".png"
    elif fmt == "png-grey":
        image, suffix = Image.fromarray(rgb[..., 0]), ".png"
    elif fmt == "png-la":
        image, suffix = Image.fromarray(image_array(rng, w, h, 2)), ".png"
    elif fmt == "png16":
        image, suffix = Image.fromarray(image_array(rng, w, h, 1, np.uint16)[..., 0]), ".png"
    elif fmt == "png-palette":
        image, suffix = Image.fromarray(rgb).convert("P", palette=Image.Palette.ADAPTIVE, colors=16), ".png"
    elif fmt == "png-1bit":
        image, suffix = Image.fromarray(rgb).convert("1"), ".png"
    elif fmt == "jpeg":
        image, suffix = Image.fromarray(rgb), ".jpg"
    elif fmt == "jpeg-grey":
        image, suffix = Image.fromarray(rgb[..., 0]), ".jpeg"
    elif fmt == "jpeg-cmyk":
        image, suffix = Image.fromarray(rgb).convert("CMYK"), ".jpg"
    elif fmt == "tiff":
        image, suffix = Image.fromarray(rgb), ".tif"
    elif fmt == "tiff-float":
        image, suffix = Image.fromarray(image_array(rng, w, h, 1, np.float32)[..., 0] * rng.choice([1.0, 1e9, -1.0])), ".tiff"
    elif fmt == "tiff-16":
        image, suffix = Image.fromarray(image_array(rng, w, h, 1, np.uint16)[..., 0]), ".tif"
    elif fmt == "bmp":
        image, suffix = Image.fromarray(rgb), ".bmp"
    elif fmt == "tga":
        image, suffix = Image.fromarray(rgb), ".tga"
    elif fmt == "webp":
        image, suffix = Image.fromarray(rgb), ".webp"
    elif fmt == "dds":
        image, suffix = Image.fromarray(image_array(rng, w, h, 4)), ".dds"
    else:
        image, suffix = Image.fromarray(rgb).convert("P"), ".gif"
    path = folder / f"map{suffix}"
    try:
        image.save(path, **{k: v for k, v in save.items() if v})
    except (OSError, ValueError, KeyError):  # a format this Pillow cannot write: fall back to PNG
        path = folder / "map.png"
        Image.fromarray(rgb).save(path)
    return path


def _mutate_image(rng: random.Random, path: Path) -> tuple[Path, str]:
    data = path.read_bytes()
    what = rng.choice(["truncate", "truncate", "flip", "flip", "bytes", "claim-30000", "claim-huge-16bit",
                       "claim-12000", "png-plte-after-idat", "png-bad-crc", "png-ihdr-size", "png-bad-depth",
                       "png-drop-chunk", "png-dup-ihdr", "empty", "wrong-suffix", "directory", "wide", "tall"])
    if what == "truncate":
        path.write_bytes(data[:rng.randrange(max(1, len(data)))])
    elif what == "flip":
        out = bytearray(data)
        for _ in range(rng.randint(1, 16)):
            k = rng.randrange(len(out))
            out[k] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(out))
    elif what == "bytes":
        path.write_bytes(mutate_bytes(rng, data)[0])
    elif what.startswith("claim-"):
        size = {"claim-30000": (30000, 30000, 8, 2), "claim-huge-16bit": (20000, 20000, 16, 6),
                "claim-12000": (12000, 12000, 8, 0)}[what]
        path = path.with_name("map.png")
        path.write_bytes(png_claiming(*size))
    elif what == "wide" or what == "tall":
        from PIL import Image

        shape = (1, rng.choice([16385, 20000, 40000])) if what == "wide" else (rng.choice([16385, 20000]), 1)
        path = path.with_name("map.png")
        Image.fromarray(np.full(shape, 128, np.uint8)).save(path)
    elif what.startswith("png-"):
        if not data.startswith(b"\x89PNG"):
            data = png_bytes(image_array(rng, 8, 8), "P" if "plte" in what else None)
            path = path.with_name("map.png")
        if "plte" in what:
            data = png_bytes(image_array(rng, 8, 8), "P")
        chunks = png_chunks(data)
        if what == "png-plte-after-idat":
            plte = [c for c in chunks if c[0] == b"PLTE"]
            rest = [c for c in chunks if c[0] not in (b"PLTE", b"IEND")]
            chunks = rest + plte + [(b"IEND", b"")]
            path.write_bytes(png_from_chunks(chunks))
        elif what == "png-bad-crc":
            body = b"".join(png_chunk(k, p, crc=0 if k == b"IDAT" else None) for k, p in chunks)
            path.write_bytes(b"\x89PNG\r\n\x1a\n" + body)
        elif what == "png-ihdr-size":
            w, h = rng.choice([(0, 8), (8, 0), (2 ** 31 - 1, 1), (1, 2 ** 31 - 1), (16, 16), (4, 4)])
            ihdr = struct.pack(">II", w, h) + chunks[0][1][8:]
            path.write_bytes(png_from_chunks([(b"IHDR", ihdr)] + chunks[1:]))
        elif what == "png-bad-depth":
            ihdr = bytearray(chunks[0][1])
            ihdr[8], ihdr[9] = rng.choice([(16, 3), (3, 2), (8, 5), (32, 0), (1, 6)])
            path.write_bytes(png_from_chunks([(b"IHDR", bytes(ihdr))] + chunks[1:]))
        elif what == "png-drop-chunk":
            drop = rng.choice([b"IHDR", b"IDAT", b"IEND", b"PLTE"])
            path.write_bytes(png_from_chunks([c for c in chunks if c[0] != drop]))
        else:
            path.write_bytes(png_from_chunks(chunks[:1] + chunks))
    elif what == "empty":
        path.write_bytes(b"")
    elif what == "wrong-suffix":
        new = path.with_name("map" + rng.choice([".png", ".jpg", ".exr", ".tif", ".txt", ""]))
        if new != path:
            new.write_bytes(data)
            path.unlink()
            path = new
    elif what == "directory":
        path = path.with_name("folder.png")
        path.mkdir(exist_ok=True)
    return path, f"image/{what}"


def gen_image(rng: random.Random, workdir: Path) -> Case:
    """A map file in one of Pillow's formats (or EXR), valid or damaged, for ``load_map``."""
    fmt = rng.choice(IMAGE_FORMATS)
    w, h = rng.choice([(1, 1), (2, 3), (8, 8), (16, 4), (rng.randint(1, 64), rng.randint(1, 64))])
    path = _image_file(rng, workdir, fmt, w, h)
    labels = []
    if fmt.startswith("exr") and rng.random() < 0.4:
        data = image_array(rng, w, h, 3, np.float32)
        data.reshape(-1)[rng.randrange(data.size)] = rng.choice([np.nan, np.inf, -np.inf, 65504.0 * 2, -1e30])
        write_exr(path, {"RGB": data}, half=rng.random() < 0.5)
        labels.append("image/exr-special-value")
    elif rng.random() < 0.6:
        path, label = _mutate_image(rng, path)
        labels.append(label)
    kind = rng.choice(MAP_FILE_KINDS)
    space = rng.choice([None, None, "srgb", "linear"])
    return Case("map", workdir, path, kind=kind, color_space=space, labels=[f"image/{fmt}"] + labels)


_BASE: dict = {}


def base_environment_folder() -> Path:
    """A real baked environment folder (16-texel cube from a small HDR), made once per process."""
    if "env" not in _BASE or not (_BASE["env"] / "environment.json").is_file():
        from dermis.bake.environment import environment_from_image, save_environment

        import atexit

        folder = Path(tempfile.mkdtemp(prefix="dermis-fuzz-env-"))
        atexit.register(shutil.rmtree, folder, True)
        write_hdr(folder / "source.hdr", equirect(random.Random(0), 32))
        save_environment(environment_from_image(folder / "source.hdr", 16, 8), folder / "baked")
        meta_path = folder / "baked" / "environment.json"  # the same bytes in every process: no temp path
        meta_path.write_text(json.dumps(dict(json.loads(meta_path.read_text()), source="source.hdr"), indent=2) + "\n")
        _BASE["env"] = folder / "baked"
    return _BASE["env"]


def _copy_tree(source: Path, target: Path) -> None:
    target.mkdir(parents=True, exist_ok=True)
    for item in source.iterdir():
        if item.is_file():
            shutil.copy(item, target / item.name)


def _readable_cube(path: Path) -> np.ndarray | None:
    """A cube file's pixels to mutate further, or None where an earlier mutation of this case already
    damaged it (then it stays damaged)."""
    from dermis.errors import DermisError
    from dermis.images import read_exr

    try:
        return read_exr(path).copy()
    except DermisError:
        return None


def gen_environment(rng: random.Random, workdir: Path) -> Case:
    """An equirect .hdr/.exr or a baked folder (environment.json + cube EXRs), valid or damaged."""
    form = rng.choice(["hdr", "hdr", "exr", "folder", "folder", "folder"])
    labels = [f"environment/{form}"]
    if form in ("hdr", "exr"):
        h = rng.choice([2, 4, 16, 32])
        image = equirect(rng, h)
        what = rng.choice(["valid", "nan", "inf", "huge", "negative", "black", "aspect", "tiny", "grey", "bytes",
                           "truncate", "header", "suffix-case"])
        if what == "nan":
            image[0, 0, 0] = np.nan
        elif what == "inf":
            image[h // 2, 0] = np.inf
        elif what == "huge":
            image *= np.float32(rng.choice([1e30, 3e38, 6e4]))
        elif what == "negative":
            image -= 5.0
        elif what == "black":
            image[:] = 0.0
        elif what == "aspect":
            image = image[:, : rng.choice([1, h, 3 * h // 2 or 1])] if rng.random() < 0.5 else np.concatenate([image, image], 1)
        elif what == "tiny":
            image = image[:1, :2]
        labels.append(f"environment/{what}")
        path = workdir / ("env." + ("HDR" if what == "suffix-case" else form))
        if form == "hdr":
            write_hdr(path, image)
        elif what == "grey":
            write_exr(path, {"Y": image[..., 0]})
        else:
            write_exr(path, {"RGB": image}, half=rng.random() < 0.3)
        data = path.read_bytes()
        if what == "bytes":
            path.write_bytes(mutate_bytes(rng, data)[0])
        elif what == "truncate":
            path.write_bytes(data[:rng.randrange(max(1, len(data)))])
        elif what == "header" and form == "hdr":
            text = data.replace(f"-Y {h} +X {2 * h}".encode(), rng.choice(
                [b"-Y 30000 +X 60000", b"-Y 0 +X 0", b"-Y -5 +X 10", b"+X 64 -Y 32", b"-Y 99999999999 +X 1"]))
            path.write_bytes(text)
        elif what == "header":
            path.write_bytes(mutate_bytes(rng, data[:400], 2)[0] + data[400:])
        return Case("environment", workdir, path, labels=labels)
    folder = workdir / "env"
    _copy_tree(base_environment_folder(), folder)
    meta = json.loads((folder / "environment.json").read_text())
    for _ in range(rng.choice([0, 1, 1, 1, 2, 3])):
        if not isinstance(meta, dict):
            break
        what = rng.choice(["size-special", "size-special", "sh9-special", "sh9-shape", "wrong-type", "missing-key",
                           "format", "version", "prefiltered", "cube-missing", "cube-truncated", "cube-size",
                           "cube-nan", "cube-huge", "json-bytes", "json-not-object", "sizes-mismatch"])
        labels.append(f"environment/{what}")
        try:
            if what == "size-special":
                key = rng.choice(["irradiance_size", "radiance_sizes"])
                value = rng.choice([float("inf"), float("nan"), None, 1e308, -1, 0, 16.5, "16", True, 10 ** 30])
                meta[key] = value if key == "irradiance_size" else rng.choice([[value], [16, value], value])
            elif what == "sh9-special":
                sh = meta["sh9"]
                sh[rng.randrange(9)][rng.randrange(3)] = rng.choice([float("inf"), float("nan"), None, 1e308, -1e308,
                                                                     3.5e38, "x"])
            elif what == "sh9-shape":
                meta["sh9"] = rng.choice([[], [[1, 2, 3]] * 8, [[1, 2]] * 9, [1] * 27, [[[1, 2, 3]]] * 9, {"a": 1}, "sh"])
            elif what == "wrong-type":
                meta[rng.choice(list(meta))] = junk(rng) if rng.random() < 0.5 else rng.choice([[], {}, None, 5])
                for k, v in list(meta.items()):
                    if isinstance(v, Raw):
                        meta[k] = int(str(v)[:400])
            elif what == "missing-key":
                meta.pop(rng.choice(list(meta)), None)
            elif what == "format":
                meta["format"] = rng.choice(["dermis-environment-2", "", None, 1])
            elif what == "version":
                meta["version"] = rng.choice([2, "1", "x", None, float("inf"), -1, 1.5])
            elif what == "prefiltered":
                meta["prefiltered"] = rng.choice(["no", 0, [], None])
            elif what.startswith("cube-"):
                files = sorted(folder.glob("*.exr"))
                target = rng.choice(files)
                if what == "cube-missing":
                    target.unlink()
                elif what == "cube-truncated":
                    data = target.read_bytes()
                    target.write_bytes(data[:rng.randrange(max(1, len(data)))])
                elif what == "cube-size":
                    n = rng.choice([1, 3, 8, 32])
                    write_exr(target, {"RGB": np.ones((6 * n, n, 3), np.float32)})
                elif what == "cube-nan":
                    data = _readable_cube(target)
                    if data is not None:
                        data.reshape(-1)[rng.randrange(data.size)] = rng.choice([np.nan, np.inf])
                        write_exr(target, {"RGB": data[..., :3]})
                else:
                    data = _readable_cube(target)
                    if data is not None:
                        write_exr(target, {"RGB": data[..., :3] * np.float32(rng.choice([1e30, 3e38, -1.0]))})
            elif what == "json-bytes":
                text, _ = mutate_bytes(rng, json.dumps(meta).encode())
                (folder / "environment.json").write_bytes(text)
                meta = None
                break
            elif what == "json-not-object":
                meta = rng.choice([[], 5, "x", None, [meta]])
            elif what == "sizes-mismatch":
                meta["radiance_sizes"] = rng.choice([[16, 8, 4], [16, 8, 4, 2, 1, 1], [8, 4, 2, 1], [16, 16, 8, 4, 2, 1]])
        except (KeyError, TypeError, IndexError, AttributeError, ValueError):
            labels.append("environment/skipped")
    if meta is not None or "environment/json-not-object" in labels:
        (folder / "environment.json").write_text(json.dumps(meta))
    return Case("environment", workdir, folder, labels=labels)


_LPS_CACHE: dict = {}


def _lps_sample(triangles: int) -> TinyMesh | None:
    """The first ``triangles`` triangles of the real scan, as a small mesh (None without the scan)."""
    if not LPS_GLB.is_file():
        return None
    if "arrays" not in _LPS_CACHE:
        data = LPS_GLB.read_bytes()
        json_len = struct.unpack("<I", data[12:16])[0]
        doc = json.loads(data[20:20 + json_len])
        blob = data[20 + json_len + 8:]
        prim = doc["meshes"][0]["primitives"][0]

        def read(index):
            acc = doc["accessors"][index]
            bv = doc["bufferViews"][acc["bufferView"]]
            dtype = {5123: np.uint16, 5125: np.uint32, 5126: np.float32}[acc["componentType"]]
            width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[acc["type"]]
            start = bv.get("byteOffset", 0) + acc.get("byteOffset", 0)
            return np.frombuffer(blob, dtype, acc["count"] * width, start).reshape(acc["count"], width)

        _LPS_CACHE["arrays"] = (read(prim["attributes"]["POSITION"]), read(prim["attributes"]["NORMAL"]),
                                read(prim["attributes"]["TEXCOORD_0"]), read(prim["indices"]).reshape(-1, 3))
    positions, normals, uvs, indices = _LPS_CACHE["arrays"]
    tri = indices[:triangles]
    used, remap = np.unique(tri, return_inverse=True)
    uv = uvs[used].astype(np.float32).copy()
    uv[:, 1] = 1.0 - uv[:, 1]  # build_gltf flips it back
    return TinyMesh(positions[used].astype(np.float32), normals[used].astype(np.float32), uv,
                    remap.reshape(-1, 3).astype(np.uint32))


def gen_bytes(rng: random.Random, workdir: Path) -> Case:
    """Byte-level mutation (flip, insert, delete, truncate, duplicate) of a real file of every input kind."""
    source = rng.choice(["glb", "gltf", "obj", "png", "jpg", "exr", "hdr", "toml", "environment-json",
                         "environment-exr", "lps-sample", "lps-prefix", "lps-json"])
    labels = [f"bytes/{source}"]
    if source in ("glb", "gltf", "obj"):
        path = write_tiny_mesh(rng, workdir, suffix="." + source)
        if source == "gltf" and (workdir / "mesh.bin").exists() and rng.random() < 0.5:
            path = workdir / "mesh.bin"  # damage the buffer, load the .gltf
        target, load = path, workdir / f"mesh.{source}"
    elif source in ("png", "jpg"):
        load = target = _image_file(rng, workdir, "png8" if source == "png" else "jpeg", 16, 16)
    elif source == "exr":
        load = target = _image_file(rng, workdir, rng.choice(["exr", "exr-half", "exr-grey"]), 16, 8)
    elif source == "hdr":
        load = target = workdir / "env.hdr"
        write_hdr(target, equirect(rng, 16))
    elif source == "toml":
        data = _valid_scene(rng, workdir)
        load = target = workdir / "scene.toml"
        target.write_text(toml_document(data))
    elif source.startswith("environment"):
        load = workdir / "env"
        _copy_tree(base_environment_folder(), load)
        target = load / "environment.json" if source == "environment-json" else rng.choice(sorted(load.glob("*.exr")))
    elif source == "lps-sample":
        mesh = _lps_sample(rng.choice([50, 200, 600]))
        if mesh is None:
            mesh = tiny_mesh(rng)
            labels = ["bytes/glb"]
        load = target = workdir / "lps.glb"
        g = build_gltf(mesh)
        target.write_bytes(glb_bytes(g.doc, g.blob))
    elif source == "lps-prefix":
        if not LPS_GLB.is_file():
            return gen_bytes(random.Random(rng.random()), workdir)
        load = target = workdir / "lps.glb"
        with LPS_GLB.open("rb") as f:
            target.write_bytes(f.read(rng.choice([0, 1, 12, 20, 100, 1000, 4096, 65536])))
    else:  # the real scan with its JSON chunk damaged (the whole file loads: about 1.5 s)
        if not LPS_GLB.is_file():
            return gen_bytes(random.Random(rng.random()), workdir)
        data = LPS_GLB.read_bytes()
        json_len = struct.unpack("<I", data[12:16])[0]
        text, ops = mutate_bytes(rng, data[20:20 + json_len], 1)
        text = (text + b" " * json_len)[:json_len]
        load = target = workdir / "lps.glb"
        target.write_bytes(data[:20] + text + data[20 + json_len:])
        labels.append("bytes/" + "-".join(ops))
        return Case("scene", workdir, load, labels=labels)
    if source != "lps-prefix":
        mutated, ops = mutate_bytes(rng, target.read_bytes())
        target.write_bytes(mutated)
        labels.append("bytes/" + "-".join(ops))
    if source in ("png", "jpg", "exr"):
        return Case("map", workdir, load, kind=rng.choice(MAP_FILE_KINDS), labels=labels)
    if source in ("hdr",) or source.startswith("environment"):
        return Case("environment", workdir, load, labels=labels)
    return Case("scene", workdir, load, labels=labels)


def gen_cli(rng: random.Random, workdir: Path) -> Case:
    """A command line for render, bake or info with bad values (judged by exit code and output)."""
    parameters, techniques, presets = _dermis_names()
    command = rng.choice(["render"] * 6 + ["bake"] * 4 + ["info", "bogus"])
    labels = []

    def mesh_arg():
        return write_tiny_mesh(rng, workdir, suffix=rng.choice([".obj", ".glb"])).name

    def image_arg(name="in.png", size=8, channels=3):
        (workdir / name).write_bytes(png_bytes(image_array(rng, size, size, channels)))
        return name

    def bad_out(default: str, suffixes=(".png",)) -> str:
        what = rng.choice(["parent-is-file", "long-name", "bad-suffix", "is-dir", "missing-dir", "no-suffix"])
        labels.append(f"cli/out-{what}")
        (workdir / "afile").write_text("x")
        (workdir / "adir.png").mkdir(exist_ok=True)
        return {"parent-is-file": "afile/" + default, "long-name": "o" * 300 + suffixes[0],
                "bad-suffix": "out" + rng.choice([".jpg", ".tif", ".PNG2", ".exr.gz", ".hdr"]), "is-dir": "adir.png",
                "missing-dir": "nowhere/" + default, "no-suffix": "out"}[what]

    if command == "info":
        args = ["info"] + rng.choice([[], ["--json"], ["--bogus"], ["extra"]])
        labels.append("cli/info")
    elif command == "bogus":
        args = rng.choice([["bogus"], ["render", "--help"], ["bake", "bogus"], ["--version"], ["render", "--bogus"]])
        labels.append("cli/usage")
    elif command == "render":
        args = ["render"]
        source = rng.random()
        if source < 0.25:
            pass  # the default head
        elif source < 0.85:
            args.append(mesh_arg())
        else:
            args.append(rng.choice(["missing.obj", "afile", ".", "x" * 300 + ".glb", "scene.toml"]))
            (workdir / "afile").write_text("x")
            labels.append("cli/source-bad")
        opts = {"--out": "out.png" if rng.random() < 0.8 else "out.exr", "--size": "48x32", "--samples": "0"}
        bad = {
            "--size": ["0x0", "-1x5", "99999x99999", "1e3x2", "abc", "48x", "x32", "48x32x2", "1x1", "8193x1",
                       "1x8193", "8192x1", " 48 x 32 ", "48X32", "٤٨x٣٢", ""],
            "--samples": ["-1", "17", "99999999999999999999", "abc", "1.5", "16", "0", "2"],
            "--set": ["exposure=nan", "exposure=inf", "exposure=1e400", "exposure=abc", "=", "unknown=1", "exposure",
                      "background=1,2", "background=nan,0,0", "background=a,b,c", "specular_power=1e309",
                      "rim_color=0.5", "sweat==1", "exposure=-0", " exposure = 1 "],
            "--view": ["top", "", "FRONT", "left"],
            "--layer": ["bogus", "", "texture-space-blurred", "sss-mask", "normals", "translucency"],
            "--preset": ["bogus", "", "backlit", "Outdoor"],
            "--pipeline": ["bogus", "", "texture-space", "single_pass"],
            "--ts-size": ["0", "-1", "63", "64", "4097", "abc", "1e3"],
            "--units-per-meter": ["0", "-1", "nan", "inf", "-inf", "1e-320", "1e308", "abc"],
            "--map": ["color", "color=", "=x.png", "bogus=x.png", "color@rec709=x.png", "color=missing.png",
                      "color@=in.png", "color=in.png", "normal@linear=in.png", "color=afile"],
            "--environment": ["missing.hdr", "missing", ".", "in.png", "afile"],
            "--uv-origin": ["middle", "", "top-left"],
            "--enable": ["bogus", "", "ramp"],
            "--disable": ["bogus", "specular"],
        }
        for _ in range(rng.choice([1, 1, 1, 2, 3])):
            option = rng.choice(list(bad) + ["--out"])
            if option == "--out":
                opts["--out"] = bad_out("out.png", (".png", ".exr"))
                continue
            value = rng.choice(bad[option])
            labels.append(f"cli/render{option}")
            if option == "--map":
                image_arg()
                (workdir / "afile").write_text("x")
            if option in ("--set", "--map", "--enable", "--disable"):
                args += [option, value]
            else:
                opts[option] = value
            if option == "--ts-size":
                opts["--pipeline"] = "texture-space"
        for option, value in opts.items():
            args += [option, value]
    else:
        sub = rng.choice(["perspiration", "normal-from-height", "combine-normals", "blur-normals", "saturate-color",
                          "ao", "thickness", "masks", "environment", "scene"])
        labels.append(f"cli/bake-{sub}")
        numbers = ["nan", "inf", "-inf", "-1", "0", "1e308", "1e400", "abc", "1e-320"]
        ints = ["0", "15", "16", "-1", "8193", "abc", "99999999999999999999", "1.5"]
        if sub == "perspiration":
            args = ["bake", "perspiration", "--out", "p.png", "--size", rng.choice(ints + ["16", "32"]),
                    "--seed", rng.choice(["0", "-1", str(2 ** 70), "x"])]
        elif sub == "normal-from-height":
            args = ["bake", "normal-from-height", image_arg("h.png", rng.choice([1, 2, 8]), rng.choice([1, 3, 4])),
                    "--out", "n.png", "--strength", rng.choice(numbers + ["12"])]
            args += rng.choice([[], ["--green-down"]])
        elif sub == "combine-normals":
            args = ["bake", "combine-normals", image_arg("a.png", rng.choice([4, 8])), image_arg("b.png", rng.choice([8, 16])),
                    "--out", "c.png"]
        elif sub == "blur-normals":
            args = ["bake", "blur-normals", image_arg("n.png", rng.choice([1, 8]), rng.choice([1, 3])), "--out", "b.png",
                    "--radius", rng.choice(numbers + ["1e6", "8"])]
        elif sub == "saturate-color":
            args = ["bake", "saturate-color", image_arg("c.png", 8, rng.choice([1, 3, 4])), "--out", "s.png",
                    "--amount", rng.choice(numbers + ["0.6"])]
        elif sub in ("ao", "thickness"):
            args = ["bake", sub, mesh_arg(), "--out", "a.png" if sub == "ao" else rng.choice(["t.exr", "t.png"]),
                    "--size", rng.choice(["16", "16", "15", "-1", "abc"]), "--rays", rng.choice(["1", "1", "0", "-5", "4097"])]
            if sub == "thickness" and rng.random() < 0.6:
                args += ["--units-per-meter", rng.choice(numbers)]
            if rng.random() < 0.2:
                args += ["--uv-origin", rng.choice(["middle", "top-left"])]
        elif sub == "masks":
            args = ["bake", "masks", mesh_arg(), "--out-dir", "masks", "--size", rng.choice(["16", "16", "15"]),
                    "--rays", rng.choice(["1", "1", "0"]), "--units-per-meter", rng.choice(numbers + ["1"])]
        elif sub == "environment":
            hdr = []
            if rng.random() < 0.7:
                write_hdr(workdir / "e.hdr", equirect(rng, 8))
                hdr = [rng.choice(["e.hdr", "e.hdr", "missing.hdr", "afile", "."])]
                (workdir / "afile").write_text("x")
            args = ["bake", "environment", *hdr, "--out-dir", rng.choice(["env", "env", "afile", "."])]
            (workdir / "afile").write_text("x")
        else:
            args = ["bake", "scene", mesh_arg(), "--out-dir", "baked", "--size", "16", "--rays", "1"]
            if rng.random() < 0.5:
                args += ["--units-per-meter", rng.choice(numbers)]
            if rng.random() < 0.3:
                args += ["--map", rng.choice(["color=" + image_arg(), "bogus=x", "color=missing.png"])]
        if rng.random() < 0.3 and "--out" in args:
            k = args.index("--out")
            args[k + 1] = bad_out(args[k + 1], (Path(args[k + 1]).suffix,))
    return Case("cli", workdir, args=args, labels=labels)


GENERATORS = {"scene": gen_scene, "gltf": gen_gltf, "obj": gen_obj, "image": gen_image,
              "environment": gen_environment, "bytes": gen_bytes, "cli": gen_cli}


def make_case(cls: str, seed: int, index: int, work_root: Path) -> Case:
    """Case ``index`` of ``cls`` under ``seed``: the same files and arguments every time."""
    if cls not in GENERATORS:
        raise ValueError(f"unknown class '{cls}'; known: {', '.join(CLASSES)}")
    workdir = Path(work_root) / f"{cls}-{seed}-{index}"
    if workdir.exists() or workdir.is_symlink():
        shutil.rmtree(workdir, ignore_errors=True)
    workdir.mkdir(parents=True)
    rng = random.Random(f"dermis-fuzz:{cls}:{seed}:{index}")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        case = GENERATORS[cls](rng, workdir)
    if case.target in ("scene", "map", "environment") and case.pipeline == "single-pass" and rng.random() < 0.15:
        case.pipeline = "texture-space"
    return replace(case, cls=cls, seed=seed, index=index)


def case_strategy(cls: str, work_root: Path, seed: int = 0):
    """The cases of ``cls`` as a hypothesis strategy (needs the ``hypothesis`` package)."""
    from hypothesis import strategies as st

    return st.integers(min_value=0, max_value=2 ** 31 - 1).map(lambda index: make_case(cls, seed, index, work_root))


# --- running one case -----------------------------------------------------------------------------------
@contextlib.contextmanager
def _time_limit(seconds: float):
    def alarm(signum, frame):
        raise CaseTimeout(f"over {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@contextlib.contextmanager
def _in_folder(folder: Path):
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


_BASE_SCENE: dict = {}


def base_scene():
    """The scene the map and environment cases are drawn on: a small fixed mesh, no maps."""
    if "scene" not in _BASE_SCENE:
        from dermis.scene.scene import load_scene

        folder = Path(tempfile.mkdtemp(prefix="dermis-fuzz-base-"))
        path = write_tiny_mesh(random.Random(1), folder, suffix=".obj")
        _BASE_SCENE["scene"] = load_scene(path)
        shutil.rmtree(folder, ignore_errors=True)
    return _BASE_SCENE["scene"]


def _judge_frame(image: np.ndarray) -> str | None:
    """What is wrong with an accepted frame. dermis' own check comes first: a frame it refuses to
    deliver (nothing of the mesh in view, NaN pixels) is a clean rejection, as ``dermis render`` gives."""
    from dermis.output import check_frame

    check_frame(image)
    rgb = np.asarray(image, np.float64)[..., :3]
    if not np.isfinite(image).all():
        return f"the frame holds {int((~np.isfinite(image)).any(axis=-1).sum())} non-finite pixels"
    if image.shape[-1] == 4 and float(np.asarray(image)[..., 3].max()) <= 0.0:
        return "nothing covered: the frame is all background"
    if float(rgb.std()) == 0.0:
        return f"blank frame: every pixel {tuple(float(v) for v in rgb.reshape(-1, 3)[0])}"
    return None


def _render(scene, environment=None, pipeline: str = "single-pass") -> str | None:
    from dermis.render.renderer import Renderer

    renderer = Renderer(scene, size=RENDER_SIZE, samples=0, environment=environment)
    try:
        return _judge_frame(renderer.render(encoding="linear", pipeline=pipeline))
    finally:
        renderer.release()


def _execute(case: Case) -> str | None:
    """Feed the case to dermis; returns a problem with the frame (garbage) or None."""
    if case.target == "scene":
        from dermis.scene.scene import load_scene

        scene = load_scene(case.path, **case.kwargs)
        return _render(scene, pipeline=case.pipeline)
    if case.target == "map":
        from dermis.params import Params
        from dermis.scene.maps import load_map

        image = load_map(case.kind, case.path, case.color_space)
        return _render(replace(base_scene(), maps={case.kind: image}, params=Params()), pipeline=case.pipeline)
    if case.target == "environment":
        from dermis.bake.environment import load_environment
        from dermis.params import Params

        cubes = load_environment(case.path, 16, 8)
        return _render(replace(base_scene(), params=Params()), environment=cubes, pipeline=case.pipeline)
    raise ValueError(case.target)


def _reset_gl() -> None:
    from dermis.render import context

    ctx = context._shared
    if ctx is not None:
        ctx.enable_only(0)
        if ctx.screen is not None:
            ctx.screen.use()
        if hasattr(ctx, "gc"):
            ctx.gc()


def _exception_outcome(kind: str, exc: BaseException, tb, seconds: float, detail: str | None = None) -> Outcome:
    where, origin = _frames(tb)
    text = "".join(traceback.format_exception(type(exc), exc, tb))
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return Outcome(kind, detail if detail is not None else message[:300], type(exc).__name__, where, origin, text, seconds)


def _run_cli(case: Case, started: float) -> Outcome:
    from typer.testing import CliRunner

    from dermis.cli import app

    result = CliRunner().invoke(app, case.args)
    seconds = time.perf_counter() - started
    exc = result.exception
    if exc is not None and not isinstance(exc, SystemExit):
        tb = result.exc_info[2] if result.exc_info else exc.__traceback__
        return _exception_outcome("exception", exc, tb, seconds)
    output = result.output or ""
    stderr = getattr(result, "stderr", "") or output
    if "Traceback" in output:
        return Outcome("exception", "a traceback was printed", "Traceback", "", "", output[-3000:], seconds)
    if result.exit_code == 0:
        if case.args and case.args[0] == "render" and "--help" not in case.args:
            problem = _judge_output(case)
            if problem:
                return Outcome("garbage", problem, "", "", "", "", seconds, True)
        return Outcome("ok", "", seconds=seconds, rendered=case.args[:1] == ["render"])
    if result.exit_code == 2:
        lines = [line for line in stderr.splitlines() if line.strip() and not line.startswith("notice:")]
        if len(lines) == 1 and lines[0].startswith("error: "):
            problem = _message_problem(lines[0][len("error: "):])
            if problem:
                return Outcome("bad-message", f"{problem}: {lines[0][:200]}", "", "", "", stderr, seconds)
            return Outcome("rejected", lines[0][:300], seconds=seconds)
        if any("Usage:" in line for line in lines):
            text = " ".join(line.strip("│╭╮╰╯─ ") for line in lines if "Usage:" not in line and "Try '" not in line)
            return Outcome("bad-message", f"a {len(lines)}-line usage box, not one 'error:' line: {text.strip()[:200]}",
                           "UsageError", "typer/click usage error", "", stderr, seconds)
        return Outcome("bad-message", f"exit 2 with {len(lines)} lines: {' | '.join(lines)[:200]}", "", "", "",
                       stderr, seconds)
    return Outcome("exception", f"exit code {result.exit_code}: {output.strip()[-200:]}", f"exit {result.exit_code}",
                   "", "", output[-3000:], seconds)


def _judge_output(case: Case) -> str | None:
    args = case.args
    out = args[args.index("--out") + 1] if "--out" in args else "head.png"
    path = case.workdir / out
    if not path.is_file():
        return f"exit 0 but {out} was not written"
    from dermis.images import read_image

    data = read_image(path)
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        return f"{out} holds non-finite pixels"
    if "--layer" in args or min(data.shape[:2]) < 8:
        return None  # a single layer (translucency without masks) or a sliver of a frame may be one colour
    if float(np.asarray(data, np.float64)[..., :3].std()) == 0.0:
        return f"{out} is blank (one colour)"
    return None


@contextlib.contextmanager
def _captured_output():
    """Everything written while the block runs: descriptors 1 and 2 (native libraries), Python's
    sys.stdout and sys.stderr, and warnings. Yields a list that holds the text afterwards."""
    import io

    text: list[str] = []
    sinks = {fd: tempfile.TemporaryFile() for fd in (1, 2)}
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = {fd: os.dup(fd) for fd in sinks}
    py_out, py_err = io.StringIO(), io.StringIO()
    try:
        for fd, sink in sinks.items():
            os.dup2(sink.fileno(), fd)
        with contextlib.redirect_stdout(py_out), contextlib.redirect_stderr(py_err), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield text
    finally:
        for fd in sinks:
            os.dup2(saved[fd], fd)
            os.close(saved[fd])
        for fd, sink in sinks.items():
            sink.seek(0)
            text.append(sink.read().decode("utf-8", "replace"))
            sink.close()
        text += [py_out.getvalue(), py_err.getvalue()]
        text += [f"{w.category.__name__}: {w.message}" for w in caught]


def run_case(case: Case, timeout: float = CASE_TIMEOUT) -> Outcome:
    """Run one case and classify it; what it printed outside the CLI's own channel is "noise"
    (an API call must print nothing; the CLI's lines are judged by :func:`_run_cli`)."""
    with _captured_output() as printed:
        outcome = _run_case_quietly(case, timeout)
    said = "\n".join(t.strip() for t in printed if t.strip())
    if said and outcome.kind in ("ok", "rejected"):
        return Outcome("noise", f"printed outside dermis' messages: {said[:200]!r}", seconds=outcome.seconds)
    return outcome


def _run_case_quietly(case: Case, timeout: float = CASE_TIMEOUT) -> Outcome:
    """Run one case in this process (main thread: SIGALRM) and classify what happened."""
    from dermis.errors import DermisError
    from dermis.params import ParamError

    started = time.perf_counter()
    try:
        with _in_folder(case.workdir), _time_limit(timeout):
            if case.target == "cli":
                return _run_cli(case, started)
            problem = _execute(case)
    except CaseTimeout as exc:
        return _exception_outcome("hang", exc, exc.__traceback__, time.perf_counter() - started,
                                  f"no result after {timeout:g} s")
    except (DermisError, ParamError) as exc:
        seconds = time.perf_counter() - started
        message = str(exc)
        problem = _message_problem(message)
        if problem:
            outcome = _exception_outcome("bad-message", exc, exc.__traceback__, seconds)
            outcome.detail = f"{problem}: {message[:200]!r}"
            return outcome
        return Outcome("rejected", message[:300], type(exc).__name__, seconds=seconds)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # RecursionError, MemoryError, ... are all findings
        return _exception_outcome("exception", exc, exc.__traceback__, time.perf_counter() - started)
    finally:
        with contextlib.suppress(Exception):
            _reset_gl()
    seconds = time.perf_counter() - started
    if problem:
        return Outcome("garbage", problem, seconds=seconds, rendered=True)
    return Outcome("ok", seconds=seconds, rendered=True)


# --- many cases: the report -----------------------------------------------------------------------------
@dataclass
class Finding:
    key: tuple
    outcome: str
    cls: str
    error_type: str
    where: str
    origin: str
    detail: str
    reproducer: str
    label: str
    count: int = 1
    classes: set = field(default_factory=set)
    saved: str = ""

    def one_line(self) -> str:
        place = self.where or self.origin or self.label
        extra = f" (raised in {self.origin})" if self.origin and self.origin != self.where else ""
        return (f"[{self.outcome}] {self.error_type or '-'} at {place}{extra}: {self.detail[:160]} "
                f"-- {self.count} case(s), first {self.reproducer} ({self.label})")


@dataclass
class Report:
    classes: list
    seed: int
    out_dir: Path
    counts: dict = field(default_factory=dict)  # class -> Counter of outcomes
    seconds: dict = field(default_factory=dict)  # class -> total seconds
    findings: list = field(default_factory=list)

    @property
    def bad(self) -> int:
        return sum(c[k] for c in self.counts.values() for k in BAD_OUTCOMES)

    def for_class(self, cls: str) -> list:
        return [f for f in self.findings if cls in f.classes]

    def table(self) -> str:
        rows = ["| class | cases | " + " | ".join(OUTCOMES) + " | s/case |", "|" + " --- |" * (len(OUTCOMES) + 3)]
        total = Counter()
        for cls in self.classes:
            c = self.counts.get(cls, Counter())
            n = sum(c.values())
            total.update(c)
            rows.append(f"| {cls} | {n} | " + " | ".join(str(c[k]) for k in OUTCOMES)
                        + f" | {self.seconds.get(cls, 0.0) / max(n, 1):.3f} |")
        n = sum(total.values())
        rows.append(f"| **all** | {n} | " + " | ".join(str(total[k]) for k in OUTCOMES)
                    + f" | {sum(self.seconds.values()) / max(n, 1):.3f} |")
        return "\n".join(rows)

    def findings_text(self, findings=None) -> str:
        findings = self.findings if findings is None else findings
        if not findings:
            return "no findings"
        lines = []
        for i, f in enumerate(findings, 1):
            lines.append(f"{i}. {f.one_line()}")
            if f.saved:
                lines.append(f"   files: {f.saved}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        return {
            "seed": self.seed, "classes": self.classes, "out_dir": str(self.out_dir),
            "counts": {cls: {k: self.counts.get(cls, Counter())[k] for k in OUTCOMES} for cls in self.classes},
            "seconds_per_case": {cls: self.seconds.get(cls, 0.0) / max(sum(self.counts.get(cls, Counter()).values()), 1)
                                 for cls in self.classes},
            "findings": [{"outcome": f.outcome, "error_type": f.error_type, "where": f.where, "origin": f.origin,
                          "detail": f.detail, "reproducer": f.reproducer, "label": f.label, "count": f.count,
                          "classes": sorted(f.classes), "saved": f.saved} for f in self.findings],
        }


def finding_key(case: Case, outcome: Outcome) -> tuple:
    if outcome.kind == "garbage":  # no traceback: the frame's problem and the mutations that led to it
        labels = "+".join(sorted({re.sub(r"-[-\d.e+]+$", "", label) for label in case.labels})) or case.label
        return ("garbage", case.cls, re.sub(r"\d+", "N", outcome.detail.split(":")[0]), labels)
    if outcome.kind == "bad-message":
        return ("bad-message", outcome.where or outcome.error_type, re.sub(r"\d+", "N", outcome.detail.split(":")[0]))
    if outcome.kind == "hang":
        return ("hang", outcome.where or case.label)
    if outcome.kind == "noise":  # what was printed, digits and paths blurred
        return ("noise", case.cls, re.sub(r"\d+|/\S+", "N", outcome.detail)[:80])
    if outcome.where or outcome.origin:
        return ("exception", outcome.error_type, outcome.where or outcome.origin)
    return ("exception", outcome.error_type, re.sub(r"\d+", "N", outcome.detail[:60]))


def _copy_case_files(source: Path, target: Path, limit: int = 20 << 20) -> None:
    """Copy a case's folder; FIFOs and symlinks are recreated, never read."""
    total = 0
    for dirpath, dirnames, filenames in os.walk(source, followlinks=False):
        rel = Path(dirpath).relative_to(source)
        (target / rel).mkdir(parents=True, exist_ok=True)
        for name in filenames + [d for d in dirnames if (Path(dirpath) / d).is_symlink()]:
            item, dest = Path(dirpath) / name, target / rel / name
            try:
                mode = item.lstat().st_mode
                if stat.S_ISLNK(mode):
                    dest.symlink_to(os.readlink(item))
                elif stat.S_ISFIFO(mode):
                    os.mkfifo(dest)
                elif stat.S_ISREG(mode) and total + item.stat().st_size <= limit:
                    shutil.copy2(item, dest)
                    total += item.stat().st_size
            except OSError:
                pass


def _save_finding(case: Case, outcome: Outcome, out_dir: Path, number: int) -> str:
    slug = re.sub(r"[^A-Za-z0-9]+", "-", f"{outcome.kind}-{outcome.error_type}-{case.cls}")[:60].strip("-")
    target = out_dir / "findings" / f"{number:03d}-{slug}"
    if target.exists():
        shutil.rmtree(target, ignore_errors=True)
    _copy_case_files(case.workdir, target / "files")
    (target / "case.txt").write_text(
        case.describe() + f"\n\noutcome: {outcome.kind}\ntype: {outcome.error_type}\nwhere: {outcome.where}\n"
        f"origin: {outcome.origin}\ndetail: {outcome.detail}\nseconds: {outcome.seconds:.2f}\n\n{outcome.traceback}\n")
    return str(target)


def _mapped_bytes() -> int:
    """This process's virtual memory size (Linux), 0 where unknown."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


@contextlib.contextmanager
def fuzz_environment(out_dir: Path, memory_limit: int | None = MEMORY_LIMIT):
    """The process settings a run needs: a private bake cache and a cap on the address space."""
    cache_before = os.environ.get("DERMIS_CACHE")
    os.environ["DERMIS_CACHE"] = str(out_dir / "cache")
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if memory_limit:  # on top of what the process already maps (a pytest run may hold several GiB)
        limit = _mapped_bytes() + memory_limit
        limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
        limit = limit if soft == resource.RLIM_INFINITY else min(limit, soft)
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        if cache_before is None:
            os.environ.pop("DERMIS_CACHE", None)
        else:
            os.environ["DERMIS_CACHE"] = cache_before


def run(classes=CLASSES, cases: int = 50, seed: int = 0, out_dir: str | Path | None = None,
        timeout: float = CASE_TIMEOUT, progress=None, keep_work: bool = False) -> Report:
    """Run ``cases`` cases of each class in ``classes``; findings are saved under ``out_dir``/findings."""
    classes = list(classes)
    for cls in classes:
        if cls not in GENERATORS:
            raise ValueError(f"unknown class '{cls}'; known: {', '.join(CLASSES)}")
    out_dir = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="dermis-fuzz-"))
    out_dir.mkdir(parents=True, exist_ok=True)
    work_root = out_dir / "work"
    report = Report(classes, seed, out_dir)
    by_key: dict = {}
    with fuzz_environment(out_dir):
        for cls in classes:
            report.counts[cls] = Counter()
            report.seconds[cls] = 0.0
            for index in range(cases):
                started = time.perf_counter()
                try:
                    case = make_case(cls, seed, index, work_root)
                except (KeyboardInterrupt, SystemExit):
                    raise
                except BaseException as exc:  # a generator bug: say so, do not hide it as a dermis finding
                    raise RuntimeError(f"the fuzz generator failed for {cls}:{seed}:{index}") from exc
                outcome = run_case(case, timeout)
                report.counts[cls][outcome.kind] += 1
                report.seconds[cls] += time.perf_counter() - started
                if outcome.bad:
                    key = finding_key(case, outcome)
                    if key in by_key:
                        by_key[key].count += 1
                        by_key[key].classes.add(cls)
                    else:
                        finding = Finding(key, outcome.kind, cls, outcome.error_type, outcome.where, outcome.origin,
                                          outcome.detail, case.reproducer, case.label, classes={cls})
                        finding.saved = _save_finding(case, outcome, out_dir, len(report.findings) + 1)
                        by_key[key] = finding
                        report.findings.append(finding)
                if progress:
                    progress(case, outcome)
                if not keep_work:
                    shutil.rmtree(case.workdir, ignore_errors=True)
    if not keep_work:
        shutil.rmtree(work_root, ignore_errors=True)
    return report


def replay(reproducer: str, out_dir: str | Path | None = None, timeout: float = CASE_TIMEOUT) -> tuple[Case, Outcome]:
    """Rebuild and rerun one case from ``CLASS:SEED:INDEX``; its files stay under ``out_dir``/work."""
    cls, seed, index = reproducer.split(":")
    out_dir = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="dermis-fuzz-replay-"))
    with fuzz_environment(out_dir):
        case = make_case(cls, int(seed), int(index), out_dir / "work")
        return case, run_case(case, timeout)
