"""The physical look's measured accuracy against the stored path-traced references, on the small canonical
scenes (64x64, a second or two in all).

Two checks per scene. The stated bounds (each the value measured when they were set, plus a margin) fail
a regression even if the measurement file is regenerated with it. The stored measurement
(docs/images/accuracy/results.json, which docs/accuracy.md and the README quote) must still be what the
code measures, within the margin, so a change that moves the numbers either way fails until
``python scripts/make_references.py --report`` and ``python scripts/make_docs.py --numbers`` have
measured it again and the docs say so.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dermis.reference import compare as cmp
from dermis.reference import scenes

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "images" / "accuracy" / "results.json"
MARGIN = 0.02  # metric units; FLIP differences under about 0.02 mean nothing (docs/accuracy.md)

# scene: the physical look's (rel. RMSE* at most, brightness between, FLIP at most). Measured on llvmpipe when
# set (issue 23: the specular as the reference's one lobe, the slab's scattered transmittance by the far face's
# cosine): sphere-front 0.052 / 0.973 / 0.133; sphere-side 0.129 / 0.872 / 0.505; sphere-back 0.095 / 1.036 /
# 0.890 (was 0.656 / 1.375); slab-back 0.332 / 1.115 / 0.497 (was 0.492 / 0.657 / 0.887, its green and blue
# far too dark).
BOUNDS = {
    "sphere-front": (0.07, (0.94, 1.00), 0.15),
    "sphere-side": (0.15, (0.84, 0.91), 0.53),
    "sphere-back": (0.12, (1.00, 1.07), 0.92),
    "slab-back": (0.36, (1.08, 1.15), 0.52),
}


@pytest.fixture(scope="module")
def measured():
    out = {}
    for name in BOUNDS:
        canonical = scenes.build(name)
        reference = cmp.read_reference(cmp.stored_reference_path(name), name)
        comparison = cmp.compare(canonical.scene, reference, ["physical", "single-pass"], frames=0, name=name,
                                 shadow_size=canonical.shadow_size)
        out[name] = {r.mode: r for r in comparison.results}
    return out


@pytest.mark.parametrize("name", list(BOUNDS))
def test_the_physical_look_stays_within_its_measured_accuracy(measured, name):
    rmse, (low, high), flip = BOUNDS[name]
    physical = measured[name]["physical"]
    assert physical.rel_rmse <= rmse, (name, physical.rel_rmse)
    assert low <= physical.ratio <= high, (name, physical.ratio)
    assert physical.flip <= flip, (name, physical.flip)
    # and closer to the path tracer than the paper's single pass, in every light
    assert physical.rel_rmse < measured[name]["single-pass"].rel_rmse - 0.2, name


@pytest.mark.parametrize("name", list(BOUNDS))
def test_the_stored_measurement_is_what_the_code_measures(measured, name):
    stored = {row["mode"]: row for row in json.loads(RESULTS.read_text())[name]["modes"]}
    for mode, result in measured[name].items():
        for metric in ("rel_rmse", "ratio", "flip"):
            now, then = getattr(result, metric), stored[mode][metric]
            assert now == pytest.approx(then, abs=MARGIN), (
                f"{name} {mode} {metric}: measured {now:.3f}, {RESULTS.name} says {then:.3f}: run "
                "scripts/make_references.py --report, then scripts/make_docs.py --numbers")
