"""The parameter table and the uniform block generated from it."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.params import PARAMETERS, TECHNIQUES, ParamError, Params, parse_assignment
from dermis.render import uniforms


def test_defaults_are_in_range_and_documented():
    for p in PARAMETERS:
        values = p.default if p.kind == "color" else (p.default,)
        assert all(p.min <= v <= p.max for v in values), p.name
        assert p.doc and p.name.isidentifier()
    assert len({t.define for t in TECHNIQUES}) == len(TECHNIQUES)


def test_assignments_validate():
    assert parse_assignment("specular_power=60") == ("specular_power", 60.0)
    assert parse_assignment("background=0.1,0.2,0.3") == ("background", (0.1, 0.2, 0.3))
    for bad in ("specular_power=abc", "specular_power=-1", "background=1,2", "nope=1", "exposure=inf"):
        with pytest.raises(ParamError):
            parse_assignment(bad)


def test_uniform_block_layout_matches_the_gpu(ctx):
    """Write distinct values through pack(), read every one back in GLSL by its name."""
    from dermis.render import shader_source

    params = Params()
    floats = [p for p in PARAMETERS if p.kind == "float"]
    for i, p in enumerate(floats):
        params[p.name] = p.min + (p.max - p.min) * (i + 1) / (len(floats) + 2)
    colors = [p for p in PARAMETERS if p.kind == "color"]
    for i, p in enumerate(colors):
        params[p.name] = (0.1 + 0.01 * i, 0.2, 0.3 + 0.01 * i)
    names = [f"u_{p.name}" for p in floats] + [f"u_{p.name}.{c}" for p in colors for c in "rgb"]
    expected = [params[p.name] for p in floats] + [v for p in colors for v in params[p.name]]
    buffer = ctx.buffer(uniforms.pack(params))
    buffer.bind_to_uniform_block(7)
    vert = "#version 330 core\nvoid main(){vec2 p=vec2(float((gl_VertexID<<1)&2),float(gl_VertexID&2));gl_Position=vec4(p*2.0-1.0,0.0,1.0);}"
    target = ctx.texture((1, 1), 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    for start in range(0, len(names), 4):
        chunk = (names[start : start + 4] + ["0.0"] * 3)[:4]
        src = "\n".join([shader_source.GLSL_VERSION, uniforms.glsl_declaration(), "out vec4 o;",
                         f"void main() {{ o = vec4({', '.join(chunk)}); }}"])
        program = ctx.program(vertex_shader=vert, fragment_shader=src)
        program[uniforms.BLOCK_NAME].binding = 7
        fbo.use()
        ctx.viewport = (0, 0, 1, 1)
        ctx.vertex_array(program, []).render(vertices=3)
        got = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
        want = expected[start : start + 4]
        np.testing.assert_allclose(got[: len(want)], want, rtol=1e-6)


def test_presets_name_real_parameters_and_rigs():
    from dermis.params import PRESETS
    from dermis.scene.lights import LIGHT_RIGS

    for preset in PRESETS:
        assert preset.rig in LIGHT_RIGS
        params = Params()
        params.apply_preset(preset.name)  # raises on an unknown name or an out-of-range value
        for name, value in preset.values.items():
            assert params[name] == value


def test_every_parameter_and_technique_has_a_section_in_the_tables_order():
    from dermis.params import PARAMETERS, SECTION_NAMES, TECHNIQUES

    for table in (PARAMETERS, TECHNIQUES):
        sections = [entry.section for entry in table]
        assert all(s in SECTION_NAMES for s in sections)
        # contiguous and in SECTIONS' order: the panel, `dermis info` and the docs list them alike
        order = [SECTION_NAMES.index(s) for s in sections]
        assert order == sorted(order)
    assert {p.section for p in PARAMETERS} | {t.section for t in TECHNIQUES} == set(SECTION_NAMES)
