"""A GLSL uniform block described once: its std140 layout, its GLSL declaration and its packer.

The Python side owns every CPU-GPU block: the GLSL text is generated from the same fields the
packer writes by, so the two cannot disagree; ``tests/test_gpu_schema.py`` checks both against
the offsets the GL itself reports for the linked program.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

# std140 (OpenGL 4.5 core, section 7.6.2.2): (base alignment, size) in bytes, and floats per element
_TYPES = {"float": (4, 4, 1), "vec2": (8, 8, 2), "vec3": (16, 12, 3), "vec4": (16, 16, 4), "mat4": (16, 64, 16)}
_VEC4 = 16


@dataclass(frozen=True)
class Field:
    """One member: ``count`` > 0 makes it an array of that many, its length spelled ``count_name`` in GLSL."""

    name: str
    glsl_type: str
    doc: str
    count: int = 0
    count_name: str | None = None

    def __post_init__(self):
        if self.glsl_type not in _TYPES:
            raise ValueError(f"field {self.name}: std140 type {self.glsl_type!r} is not one of {sorted(_TYPES)}")

    @property
    def stride(self) -> int:
        """Bytes from one array element to the next: rounded up to a vec4 (rule 4)."""
        align, size, _ = _TYPES[self.glsl_type]
        return -(-size // _VEC4) * _VEC4 if self.count else size

    @property
    def alignment(self) -> int:
        return max(_TYPES[self.glsl_type][0], _VEC4) if self.count else _TYPES[self.glsl_type][0]

    @property
    def shape(self) -> tuple[int, ...]:
        """The shape a value must have: (4, 4) for a mat4, (3,) for a vec3, with the array's length first."""
        inner = (4, 4) if self.glsl_type == "mat4" else (() if self.glsl_type == "float" else (_TYPES[self.glsl_type][2],))
        return ((self.count,) if self.count else ()) + inner


@dataclass(frozen=True)
class Block:
    name: str
    binding: int
    fields: tuple[Field, ...]

    @cached_property
    def offsets(self) -> dict[str, int]:
        """Byte offset of each member."""
        offsets, cursor = {}, 0
        for f in self.fields:
            cursor = -(-cursor // f.alignment) * f.alignment
            offsets[f.name] = cursor
            cursor += f.stride * f.count if f.count else _TYPES[f.glsl_type][1]
        return offsets

    @property
    def size(self) -> int:
        """The block's bytes: its last member's end, rounded up to a vec4 (rule 9)."""
        last = self.fields[-1]
        end = self.offsets[last.name] + (last.stride * last.count if last.count else _TYPES[last.glsl_type][1])
        return -(-end // _VEC4) * _VEC4

    def glsl(self) -> str:
        lines = [f"layout(std140) uniform {self.name} {{"]
        for f in self.fields:
            array = f"[{f.count_name or f.count}]" if f.count else ""
            lines.append(f"    {f.glsl_type} {f.name}{array};  // {f.doc}")
        return "\n".join(lines + ["};"])

    def pack(self, values: dict) -> bytes:
        """The block's bytes from one value per field (matrices row-major, as numpy writes them)."""
        names = {f.name for f in self.fields}
        if set(values) != names:
            missing, extra = sorted(names - set(values)), sorted(set(values) - names)
            raise ValueError(f"block {self.name}: values missing for {missing}, given for unknown fields {extra}")
        data = np.zeros(self.size // 4, np.float32)
        for f in self.fields:
            value = np.asarray(values[f.name], np.float32)
            if value.shape != f.shape:
                raise ValueError(f"block {self.name}: {f.name} has shape {value.shape}, the layout wants {f.shape}")
            if f.glsl_type == "mat4":
                value = np.swapaxes(value, -1, -2)  # GLSL matrices are column-major
            elements = value.reshape(max(f.count, 1), -1)
            start = self.offsets[f.name] // 4
            for i, element in enumerate(elements):
                at = start + i * f.stride // 4
                data[at : at + element.size] = element
        return data.tobytes()
