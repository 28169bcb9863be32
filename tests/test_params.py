"""The parameter table and the uniform block generated from it."""

from __future__ import annotations

import pytest

from dermis.params import PARAMETERS, TECHNIQUES, ParamError, Params, parse_assignment


def test_defaults_are_in_range_and_documented():
    for p in PARAMETERS:
        values = p.default if p.per_channel else (p.default,)
        assert all(p.min <= v <= p.max for v in values), p.name
        assert p.doc and p.name.isidentifier()
    assert len({t.define for t in TECHNIQUES}) == len(TECHNIQUES)


def test_assignments_validate():
    assert parse_assignment("specular_power=60") == ("specular_power", 60.0)
    assert parse_assignment("background=0.1,0.2,0.3") == ("background", (0.1, 0.2, 0.3))
    for bad in ("specular_power=abc", "specular_power=-1", "background=1,2", "nope=1", "exposure=inf"):
        with pytest.raises(ParamError):
            parse_assignment(bad)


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
