"""Every CPU-GPU contract against the GL's own reflection of the linked programs.

The blocks' GLSL is generated from the same fields the packers write by (render/std140.py); here
the driver says where it put each member, and a round trip through a uniform buffer shows the
packed bytes read back as the values that went in.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")  # the suite's context is EGL's (render/context.py)

from dermis.params import PARAMETERS, Params  # noqa: E402
from dermis.render import shader_source  # noqa: E402
from dermis.render.frame_block import FRAME, MAX_SHADOW_MAPS, FrameLight, pack_frame  # noqa: E402
from dermis.render.prelude import prelude  # noqa: E402
from dermis.render.samplers import SAMPLERS, UNITS  # noqa: E402
from dermis.render.std140 import Block, Field  # noqa: E402
from dermis.render.uniforms import SKIN_PARAMS, pack  # noqa: E402
from dermis.scene.lights import MAX_LIGHTS  # noqa: E402

_VERTEX = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""


def _gl():
    from OpenGL import GL

    return GL


def _program(ctx, body: str):
    fragment = "\n".join([shader_source.GLSL_VERSION, prelude(), "out vec4 o;", f"void main() {{ {body} }}"])
    return ctx.program(vertex_shader=_VERTEX, fragment_shader=fragment)


def reflected_layout(program, block: Block) -> dict[str, tuple[int, int]]:
    """(offset, array stride) of every active member of ``block`` in the linked program, by the GL."""
    gl = _gl()
    index = gl.glGetUniformBlockIndex(program.glo, block.name)
    count = np.zeros(1, np.int32)
    gl.glGetActiveUniformBlockiv(program.glo, index, gl.GL_UNIFORM_BLOCK_ACTIVE_UNIFORMS, count)
    members = np.zeros(int(count[0]), np.int32)
    gl.glGetActiveUniformBlockiv(program.glo, index, gl.GL_UNIFORM_BLOCK_ACTIVE_UNIFORM_INDICES, members)
    indices = members.astype(np.uint32)
    offsets, strides = np.zeros(len(indices), np.int32), np.zeros(len(indices), np.int32)
    gl.glGetActiveUniformsiv(program.glo, len(indices), indices, gl.GL_UNIFORM_OFFSET, offsets)
    gl.glGetActiveUniformsiv(program.glo, len(indices), indices, gl.GL_UNIFORM_ARRAY_STRIDE, strides)
    out = {}
    for i, offset, stride in zip(indices, offsets, strides):
        name = gl.glGetActiveUniform(program.glo, int(i))[0].decode().removesuffix("[0]")
        out[name] = (int(offset), int(stride))
    return out


def _python_layout(block: Block) -> dict[str, tuple[int, int]]:
    return {f.name: (block.offsets[f.name], f.stride if f.count else 0) for f in block.fields}


@pytest.mark.parametrize("block", [SKIN_PARAMS, FRAME], ids=lambda b: b.name)
def test_block_layout_is_the_gls_own(ctx, block):
    first = block.fields[0]
    member = first.name + ("[0]" if first.count else "")
    as_vec4 = {"float": f"vec4({member})", "vec3": f"vec4({member}, 1.0)", "vec4": member, "mat4": f"{member}[0]"}
    program = _program(ctx, f"o = {as_vec4[first.glsl_type]};")
    assert program[block.name].size == block.size, "the block's size, by moderngl's reflection"
    assert reflected_layout(program, block) == _python_layout(block)


def test_a_field_on_one_side_only_fails(ctx):
    """The test above can fail: a member the packer does not know shows up in the GL's layout."""
    program = _program(ctx, "o = vec4(u_view_proj[0]);")
    shorter = Block(FRAME.name, FRAME.binding, FRAME.fields[:-1])
    assert reflected_layout(program, FRAME) != _python_layout(shorter)
    with pytest.raises(ValueError, match="missing"):
        shorter.pack({f.name: np.zeros(f.shape) for f in FRAME.fields})


def test_std140_rules_on_a_block_with_every_type(ctx):
    block = Block("Probe", 0, (Field("a", "float", ""), Field("b", "vec3", ""), Field("c", "float", ""),
                               Field("d", "vec2", ""), Field("e", "float", "", 3), Field("f", "mat4", ""),
                               Field("g", "vec3", ""), Field("h", "mat4", "", 2)))
    assert block.offsets == {"a": 0, "b": 16, "c": 28, "d": 32, "e": 48, "f": 96, "g": 160, "h": 176}
    assert block.size == 304
    fragment = "\n".join([shader_source.GLSL_VERSION, block.glsl(), "out vec4 o;",
                          "void main() { o = vec4(a + c + e[2] + d.x, b) + f[0] + vec4(g, 0.0) + h[1][0]; }"])
    program = ctx.program(vertex_shader=_VERTEX, fragment_shader=fragment)
    assert program[block.name].size == block.size
    assert reflected_layout(program, block) == _python_layout(block)


def _read_back(ctx, block: Block, data: bytes, expressions: list[str]) -> np.ndarray:
    """Each GLSL expression (a float) evaluated with the block bound to ``data``."""
    buffer = ctx.buffer(data)
    buffer.bind_to_uniform_block(block.binding)
    target = ctx.texture((1, 1), 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    got = []
    for start in range(0, len(expressions), 4):
        chunk = (expressions[start : start + 4] + ["0.0"] * 3)[:4]
        program = _program(ctx, f"o = vec4({', '.join(chunk)});")
        program[block.name].binding = block.binding
        fbo.use()
        ctx.viewport = (0, 0, 1, 1)
        ctx.vertex_array(program, []).render(vertices=3)
        got.extend(np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)[: len(expressions[start : start + 4])])
    return np.array(got)


def test_the_frame_packer_round_trips_through_the_gpu(ctx):
    rng = np.random.default_rng(3)
    view_proj = rng.normal(size=(4, 4)) + np.identity(4) * 4
    shadows = [rng.normal(size=(4, 4)) + np.identity(4) * 3 for _ in range(MAX_SHADOW_MAPS)]
    lights = [FrameLight(i % 2 == 1, rng.normal(size=3), rng.random(3), i if i < MAX_SHADOW_MAPS else -1)
              for i in range(MAX_LIGHTS)]
    sh = rng.normal(size=(9, 3))
    data = pack_frame(view_proj, (1.0, 2.0, 3.0), lights, 19.861, 5, shadow_matrices=shadows,
                      shadow_texels=(0.01, 0.02), env_mean=(0.1, 0.2, 0.3, 0.4), env_sh=sh,
                      skin_shape_mm=(1.1, 0.6, 0.3))
    checks = {  # a GLSL expression and what it must read
        "u_view_proj[1][2]": view_proj[2, 1],          # column 1, row 2
        "u_shadow_matrix[1][3][0]": shadows[1][0, 3],
        "u_camera_pos.y": 2.0,
        "u_light_vector[3].x": lights[3].vector[0], "u_light_vector[3].w": 1.0, "u_light_vector[2].w": 0.0,
        "u_light_radiance[2].z": lights[2].radiance[2],
        "u_scene.x": 19.861, "u_scene.y": MAX_LIGHTS, "u_scene.z": 5.0,
        "u_env_mean.w": 0.4, "u_shadow_texel.y": 0.02, "u_shadow_light.y": 1.0, "u_shadow_light.z": 2.0,
        "u_env_sh[8].y": sh[8, 1], "u_inv_view_proj[0][0]": np.linalg.inv(view_proj)[0, 0],
        "u_shadow_inverse[0][2][1]": np.linalg.inv(shadows[0])[1, 2],
        "u_skin_shape_mm.z": 0.3,
    }
    got = _read_back(ctx, FRAME, data, list(checks))
    np.testing.assert_allclose(got, np.array(list(checks.values()), np.float32), rtol=1e-5, atol=1e-6)


def test_every_parameter_reaches_the_gpu(ctx):
    params = Params()
    floats = [p for p in PARAMETERS if p.kind == "float"]
    for i, p in enumerate(floats):
        params[p.name] = p.min + (p.max - p.min) * (i + 1) / (len(floats) + 2)
    colors = [p for p in PARAMETERS if p.per_channel]
    for i, p in enumerate(colors):
        params[p.name] = (0.1 + 0.01 * i, 0.2, 0.3 + 0.01 * i)
    names = [f"u_{p.name}" for p in floats] + [f"u_{p.name}.{c}" for p in colors for c in "rgb"]
    expected = [params[p.name] for p in floats] + [v for p in colors for v in params[p.name]]
    np.testing.assert_allclose(_read_back(ctx, SKIN_PARAMS, pack(params), names), expected, rtol=1e-6)


def test_samplers_are_declared_once_and_bound_to_their_units(ctx):
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    assert len({s.name for s in SAMPLERS}) == len(SAMPLERS)
    for name in shader_source.shader_dir().iterdir():
        text = name.read_text()
        assert not any(line.lstrip().startswith("uniform sampler") for line in text.split("\n")), \
            f"{name.name} declares a sampler: declare it in render/samplers.py"
    renderer = Renderer(load_scene(None), size=(32, 24))
    renderer.render(Params(), size=(32, 24))
    bound = 0
    for program in renderer._programs.values():
        for sampler in SAMPLERS:
            if sampler.name in program:
                assert program[sampler.name].value == UNITS[sampler.name], sampler.name
                bound += 1
    assert bound > 10


def test_filtered_samplers_keep_units_with_sampler_state_and_fetched_ones_are_only_fetched():
    """llvmpipe has sampler state for 32 units a stage: a filtered lookup past them reads wrong (the head
    rendered dark and glossy once three map kinds pushed the packs to units 31 and 32)."""
    import re

    from dermis.render.samplers import FILTERED_UNITS

    assert max(UNITS[s.name] for s in SAMPLERS if not s.fetched) < FILTERED_UNITS
    fetched = [s.name for s in SAMPLERS if s.fetched]
    for path in shader_source.shader_dir().iterdir():
        text = path.read_text()
        for name in fetched:
            lookup = re.search(rf"\b(texture|textureLod|textureGrad|textureOffset|textureProj|SAMPLE_MAP)\(\s*{name}\b", text)
            assert lookup is None, f"{path.name} filters {name}, marked fetched in render/samplers.py"
