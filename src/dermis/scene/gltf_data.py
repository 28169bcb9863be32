"""A glTF 2.0 file's data layer: its JSON, buffers, buffer views, accessors (strided, sparse, normalized,
quantized) and images, every index and length checked before it is used.

What is wrong is said in the format's own words and names the object ("accessor 3: 12 elements do not
fit bufferView 1 (96 bytes)"), so a user can find it in the file; nothing here lets a Python error
through. The scene layer (scene.gltf_mesh) reads meshes, nodes and materials through :class:`GltfFile`.
"""

from __future__ import annotations

import base64
import binascii
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from ..errors import DermisError

GLB_MAGIC, GLB_JSON, GLB_BIN = b"glTF", 0x4E4F534A, 0x004E4942
COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
COMPONENT_NAMES = {5120: "BYTE", 5121: "UNSIGNED_BYTE", 5122: "SHORT", 5123: "UNSIGNED_SHORT", 5125: "UNSIGNED_INT",
                   5126: "FLOAT"}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
# normalized integers to floats, as the spec maps them: max(c / (2^(b-1) - 1), -1) or c / (2^b - 1)
NORMALIZE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


def glb_chunks(path: Path, raw: bytes) -> tuple[bytes, bytes | None]:
    """A .glb's JSON chunk and binary chunk (None when it has none), checked against the file's length."""
    if len(raw) < 20 or raw[:4] != GLB_MAGIC:
        raise DermisError(f"{path}: not a binary glTF (no 'glTF' header); it may be truncated or corrupt")
    version, total = struct.unpack_from("<II", raw, 4)
    if version != 2:
        raise DermisError(f"{path}: a binary glTF of version {version}; dermis reads glTF 2.0 (convert the file)")
    length, kind = struct.unpack_from("<II", raw, 12)
    if kind != GLB_JSON or 20 + length > len(raw):
        raise DermisError(f"{path}: the glb's JSON chunk is missing or runs past the file; it is truncated or corrupt")
    text, rest, blob = raw[20: 20 + length], raw[20 + length:], None
    if len(rest) >= 8:
        blob_length, blob_kind = struct.unpack_from("<II", rest, 0)
        if blob_kind == GLB_BIN:
            if 8 + blob_length > len(rest):
                raise DermisError(f"{path}: the glb's binary chunk ({blob_length} bytes) runs past the end of the file; "
                                  "it is truncated")
            blob = rest[8: 8 + blob_length]
    return text, blob


def read_document(path: Path) -> tuple[dict, bytes | None]:
    """A glTF's JSON (and a .glb's binary chunk), checked: UTF-8, a JSON object, chunks within the file."""
    raw = path.read_bytes()
    text, blob = glb_chunks(path, raw) if path.suffix.lower() == ".glb" else (raw, None)
    try:
        document = json.loads(text.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise DermisError(f"{path}: the glTF's JSON is not UTF-8 text; the file is corrupt") from None
    except (ValueError, RecursionError) as exc:
        raise DermisError(f"{path}: the glTF's JSON is not valid ({' '.join(str(exc).split())[:120]}); "
                          "the file is truncated or corrupt") from None
    if not isinstance(document, dict):
        raise DermisError(f"{path}: the glTF's JSON is not an object; the file is corrupt")
    return document, blob


def data_uri(uri: str, where: str) -> bytes:
    """The bytes of a ``data:[<mime>][;base64],<data>`` URI."""
    head, comma, payload = uri.partition(",")
    if not comma:
        raise DermisError(f"{where}: its data: URI has no ',' before the data; the file is corrupt")
    if head.endswith(";base64"):
        try:
            return base64.b64decode(payload, validate=False)
        except (binascii.Error, ValueError):
            raise DermisError(f"{where}: its data: URI is not valid base64; the file is corrupt") from None
    return unquote(payload).encode("latin-1", "replace")


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


class GltfFile:
    """One glTF file: its JSON and, read when first needed, its buffers (``where`` names it in messages)."""

    def __init__(self, path: Path):
        self.path = path
        self.doc, self._blob = read_document(path)
        self._buffers: dict[int, bytes] = {}
        self._check_asset()

    # --- the JSON, checked --------------------------------------------------------------------
    def fail(self, message: str) -> DermisError:
        return DermisError(f"{self.path}: {message}")

    def items(self, group: str) -> list:
        items = self.doc.get(group, [])
        if not isinstance(items, list):
            raise self.fail(f"'{group}' is not a list; the file is corrupt")
        return items

    def item(self, group: str, index, where: str) -> dict:
        """``group[index]`` as an object, or an error naming ``where`` it was referred to from."""
        items = self.items(group)
        singular = group[:-1] if group.endswith("s") else group
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(items):
            raise self.fail(f"{where} refers to {singular} {index!r:.20}, which does not exist "
                            f"(the file has {len(items)}); the file is corrupt")
        value = items[index]
        if not isinstance(value, dict):
            raise self.fail(f"{singular} {index} is not an object; the file is corrupt")
        return value

    def number(self, obj: dict, key: str, where: str, default=None, minimum=None, whole=False):
        value = obj.get(key, default)
        if value is None:
            if default is None:
                raise self.fail(f"{where} has no '{key}'; the file is corrupt")
            return default
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (whole and value != int(value)):
            raise self.fail(f"{where}: '{key}' is {value!r:.30}, not a {'whole ' if whole else ''}number; "
                            "the file is corrupt")
        if not np.isfinite(value) or (minimum is not None and value < minimum):
            raise self.fail(f"{where}: '{key}' is {value!r:.30}; it must be at least {minimum}")
        return int(value) if whole else float(value)

    def numbers(self, obj: dict, key: str, length: int, where: str, default) -> np.ndarray:
        value = obj.get(key, default)
        ok = isinstance(value, list) and len(value) == length and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        values = np.asarray(value, np.float64) if ok else None
        if values is None or not np.isfinite(values).all():
            raise self.fail(f"{where}: '{key}' must be {length} finite numbers; the file is corrupt")
        return values

    def _check_asset(self) -> None:
        asset = self.doc.get("asset")
        version = asset.get("version") if isinstance(asset, dict) else None
        if not isinstance(version, str):
            raise self.fail("the glTF has no asset.version; it is not a glTF 2.0 file (or it is corrupt)")
        if not version.startswith("2."):
            raise self.fail(f"the file is glTF {version:.20}; dermis reads glTF 2.0 (convert it, for example "
                            "with Blender's glTF exporter)")

    # --- buffers and views --------------------------------------------------------------------
    def buffer(self, index: int, where: str) -> bytes:
        spec = self.item("buffers", index, where)
        if index in self._buffers:
            return self._buffers[index]
        name = f"buffer {index}"
        length = self.number(spec, "byteLength", name, minimum=1, whole=True)
        uri = spec.get("uri")
        if uri is None:
            if index != 0 or self._blob is None:
                raise self.fail(f"{name} has no uri and the file has no binary chunk for it; its data is missing")
            data = self._blob
        elif not isinstance(uri, str):
            raise self.fail(f"{name}: its uri is not text; the file is corrupt")
        elif uri.startswith("data:"):
            data = data_uri(uri, f"{self.path}: {name}")
        else:
            data = self._external(uri, name)
        if len(data) < length:
            raise self.fail(f"{name} holds {len(data)} bytes where the file says {length}; "
                            f"{'the binary chunk' if uri is None else repr(uri[:60])} is truncated")
        self._buffers[index] = data
        return data

    def _external(self, uri: str, name: str) -> bytes:
        from ..user_paths import kind_of

        target = self.path.parent / unquote(uri)
        if kind_of(target, name) != "file":
            raise self.fail(f"{name}: '{unquote(uri)[:120]}' not found beside the file; copy it next to "
                            f"{self.path.name} (or export a .glb, which holds its buffers)")
        try:
            return target.read_bytes()
        except OSError as exc:
            raise self.fail(f"{name}: '{target.name}' cannot be read ({exc.strerror})") from None

    def view(self, index: int, where: str) -> tuple[bytes, int, int, int | None]:
        """(buffer bytes, byte offset, byte length, byte stride or None) of bufferView ``index``."""
        spec = self.item("bufferViews", index, where)
        name = f"bufferView {index}"
        buffer_index = spec.get("buffer")
        data = self.buffer(buffer_index, name)
        offset = self.number(spec, "byteOffset", name, 0, minimum=0, whole=True)
        length = self.number(spec, "byteLength", name, minimum=1, whole=True)
        declared = self.number(self.item("buffers", buffer_index, name), "byteLength", f"buffer {buffer_index}",
                               minimum=1, whole=True)
        if offset + length > declared:
            raise self.fail(f"{name}: bytes {offset} to {offset + length} run past buffer {buffer_index} "
                            f"({declared} bytes); the file is corrupt")
        stride = spec.get("byteStride")
        if stride is not None:
            stride = self.number(spec, "byteStride", name, minimum=4, whole=True)
            if stride > 252 or stride % 4:
                raise self.fail(f"{name}: byteStride {stride} is not a multiple of 4 from 4 to 252; the file is corrupt")
        return data, offset, length, stride

    # --- accessors ----------------------------------------------------------------------------
    def accessor(self, index: int, where: str) -> tuple[np.ndarray, dict]:
        """Accessor ``index`` as a (count, components) array in its stored type (sparse values applied;
        zeros where it has no bufferView, as the spec says), and its JSON."""
        spec = self.item("accessors", index, where)
        name = f"accessor {index}"
        component = spec.get("componentType")
        if not _is_int(component) or component not in COMPONENT_TYPES:
            raise self.fail(f"{name}: componentType {component!r:.20} is not one of glTF's "
                            f"({', '.join(map(str, COMPONENT_TYPES))}); the file is corrupt")
        kind = spec.get("type")
        if not isinstance(kind, str) or kind not in TYPE_SIZES:
            raise self.fail(f"{name}: type {kind!r:.20} is not one of {', '.join(TYPE_SIZES)}; the file is corrupt")
        count = self.number(spec, "count", name, minimum=1, whole=True)
        dtype, width = np.dtype(COMPONENT_TYPES[component]), TYPE_SIZES[kind]
        if kind.startswith("MAT") and dtype.itemsize < 4:
            raise self.fail(f"{name}: {kind} of {COMPONENT_NAMES[component]} (padded matrix columns) is not read "
                            "by dermis")
        if "bufferView" in spec:
            values = self._strided(spec, name, count, dtype, width)
        else:
            values = np.zeros((count, width), dtype)
        if "sparse" in spec:
            values = self._sparse(spec["sparse"], name, values, dtype, width)
        return values, spec

    def _strided(self, spec: dict, name: str, count: int, dtype: np.dtype, width: int) -> np.ndarray:
        data, view_offset, view_length, stride = self.view(spec["bufferView"], name)
        offset = self.number(spec, "byteOffset", name, 0, minimum=0, whole=True)
        element = dtype.itemsize * width
        stride = stride or element
        if offset % dtype.itemsize:
            raise self.fail(f"{name}: byteOffset {offset} is not a multiple of its component size "
                            f"({dtype.itemsize}); the file is corrupt")
        if stride < element:
            raise self.fail(f"{name}: its elements ({element} bytes) are wider than bufferView {spec['bufferView']}'s "
                            f"byteStride ({stride}); the file is corrupt")
        needed = offset + stride * (count - 1) + element
        if needed > view_length:
            raise self.fail(f"{name}: {count} elements do not fit bufferView {spec['bufferView']} ({view_length} bytes)")
        strided = np.ndarray((count, width), dtype.newbyteorder("<"), data, view_offset + offset,
                             (stride, dtype.itemsize))
        return np.array(strided, dtype)

    def _sparse(self, sparse, name: str, values: np.ndarray, dtype: np.dtype, width: int) -> np.ndarray:
        where = f"{name}'s sparse"
        if not isinstance(sparse, dict) or not isinstance(sparse.get("indices"), dict) \
                or not isinstance(sparse.get("values"), dict):
            raise self.fail(f"{where} has no indices and values; the file is corrupt")
        count = self.number(sparse, "count", where, minimum=1, whole=True)
        if count > len(values):
            raise self.fail(f"{where}: count {count} is more than the accessor's {len(values)} elements")
        indices_spec, values_spec = sparse["indices"], sparse["values"]
        index_type = indices_spec.get("componentType")
        if not _is_int(index_type) or index_type not in (5121, 5123, 5125):
            raise self.fail(f"{where}: indices.componentType {index_type!r:.20} is not UNSIGNED_BYTE, _SHORT or _INT")
        fake = {"bufferView": indices_spec.get("bufferView"), "byteOffset": indices_spec.get("byteOffset", 0)}
        indices = self._strided(fake, f"{where} indices", count, np.dtype(COMPONENT_TYPES[index_type]), 1)[:, 0]
        fake = {"bufferView": values_spec.get("bufferView"), "byteOffset": values_spec.get("byteOffset", 0)}
        replaced = self._strided(fake, f"{where} values", count, dtype, width)
        if indices.size and int(indices.max()) >= len(values):
            raise self.fail(f"{where}: index {int(indices.max())} is past the accessor's {len(values)} elements")
        values = values.copy()
        values[indices.astype(np.int64)] = replaced
        return values

    def floats(self, index: int, where: str, widths, allowed: dict[int, bool] | None = None) -> np.ndarray:
        """An accessor as float64, normalized integers mapped to [-1, 1] or [0, 1] as the spec says.
        ``widths``: the element sizes the attribute may have; ``allowed``: componentType -> may be
        unnormalized (KHR_mesh_quantization's integer positions and texture coordinates)."""
        values, spec = self.accessor(index, where)
        component, normalized = spec["componentType"], spec.get("normalized", False) is True
        if values.shape[1] not in widths:
            raise self.fail(f"{where}: accessor {index} is {spec['type']}; it must be "
                            f"{' or '.join(k for k, n in TYPE_SIZES.items() if n in widths and 'MAT' not in k)}")
        if component != 5126:
            allowed = allowed or {}
            if component not in allowed or (not normalized and not allowed[component]):
                kind = f"{'normalized ' if normalized else ''}{COMPONENT_NAMES[component]}"
                raise self.fail(f"{where}: accessor {index} holds {kind} values, which this attribute may not hold "
                                "(KHR_mesh_quantization lists what it may)")
            if normalized:
                return np.maximum(values.astype(np.float64) / NORMALIZE[component], -1.0)
        return values.astype(np.float64)

    # --- images -------------------------------------------------------------------------------
    def image_bytes(self, index: int, where: str) -> tuple[bytes, str]:
        """(encoded bytes, a name for messages) of image ``index``: a file beside the glTF, a data: URI or
        a bufferView."""
        spec = self.item("images", index, where)
        name = f"image {index}"
        uri = spec.get("uri")
        if isinstance(uri, str) and uri.startswith("data:"):
            return data_uri(uri, f"{self.path}: {name}"), f"{self.path} ({name}, a data: URI)"
        if isinstance(uri, str):
            return self._external(uri, name), f"{self.path} ({name}, '{unquote(uri)[:120]}')"
        if "bufferView" in spec:
            data, offset, length, _ = self.view(spec["bufferView"], name)
            return data[offset: offset + length], f"{self.path} ({name})"
        raise self.fail(f"{name} has neither a uri nor a bufferView; the file is corrupt")
