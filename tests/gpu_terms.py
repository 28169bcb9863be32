"""Evaluate GLSL shading terms on the GPU over a grid of inputs, for comparison with NumPy.

The term's own file is included unchanged from the package's shader folder; each
input array becomes a float texture read with texelFetch, and the result is
rendered to an RGBA32F target, so the numbers are exactly what the shader computes.
"""

from __future__ import annotations

import numpy as np

from dermis.render import shader_source
from dermis.render.prelude import prelude

WIDTH = 256
_VERTEX = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""


def eval_glsl(ctx, includes: list[str], body: str, inputs: dict[str, np.ndarray], samplers: dict | None = None) -> np.ndarray:
    """Run ``body`` (GLSL statements that set ``vec4 result``) once per input row.

    ``inputs`` maps a GLSL name to an (N, k) array, k <= 4; in ``body`` the name is a vec4.
    ``samplers`` maps sampler uniforms the included files declare to textures to bind.
    Returns an (N, 4) float32 array.
    """
    n = len(next(iter(inputs.values())))
    h = -(-n // WIDTH)
    textures, decls, fetches = [], [], []
    for unit, (name, values) in enumerate(inputs.items()):
        values = np.asarray(values, np.float32).reshape(n, -1)
        padded = np.zeros((WIDTH * h, 4), np.float32)
        padded[:n, : values.shape[1]] = values
        tex = ctx.texture((WIDTH, h), 4, padded.tobytes(), dtype="f4")
        tex.filter = (ctx.NEAREST, ctx.NEAREST)
        tex.use(location=unit)
        textures.append((name, unit, tex))
        decls.append(f"uniform sampler2D in_{name};")
        fetches.append(f"vec4 {name} = texelFetch(in_{name}, p, 0);")
    include_text = shader_source.expand_all(includes)
    fragment = "\n".join(
        [shader_source.GLSL_VERSION, prelude(), include_text, *decls,
         "out vec4 out_result;",
         "void main() {", "    ivec2 p = ivec2(gl_FragCoord.xy);", *("    " + f for f in fetches),
         "    vec4 result = vec4(0.0);", body, "    out_result = result;", "}"]
    )
    program = ctx.program(vertex_shader=_VERTEX, fragment_shader=fragment)
    for name, unit, _ in textures:
        if f"in_{name}" in program:
            program[f"in_{name}"] = unit
    for offset, (name, texture) in enumerate((samplers or {}).items()):
        unit = len(textures) + offset
        texture.use(location=unit)
        if name in program:  # the compiler drops samplers the body does not reach
            program[name] = unit
    target = ctx.texture((WIDTH, h), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    fbo.use()
    ctx.viewport = (0, 0, WIDTH, h)
    ctx.vertex_array(program, []).render(vertices=3)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(-1, 4)[:n].copy()
    for *_, tex in textures:
        tex.release()
    fbo.release()
    target.release()
    program.release()
    return out


def table_texture(ctx, table: np.ndarray):
    """An (H, W, C) float table as a float texture, clamped at its edges (the shaders' lookup tables)."""
    h, w, channels = table.shape
    texture = ctx.texture((w, h), channels, np.ascontiguousarray(table, np.float32).tobytes(), dtype="f4")
    texture.repeat_x = texture.repeat_y = False
    return texture
