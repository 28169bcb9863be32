"""Blood flow: how the skin's colour changes with the haemoglobin an expression moves [Jimenez et al. 2010,
"A practical appearance model for dynamic facial color"]. Their measurements show expressions pushing
blood out of stretched skin (blanching) and gathering it where skin folds or flushes; here each blood-flow
region's change of haemoglobin (animation/expressions.py) attenuates the albedo as Beer-Lambert would, by
the absorbance of oxygenated haemoglobin per channel.

The absorbance is Prahl's tabulated molar extinction of HbO2 at the sRGB primaries' dominant wavelengths
(611, 549, 465 nm: about 1,500, 45,000 and 38,000 per cm per M), relative to green's: red light passes
blood almost untouched, which is why a flush reads red. One unit of haemoglobin change is an optical
depth of ``OPTICAL_DEPTH`` in green (a quarter less green light at a change of 1). This is the model's
shape, not its full spectral inversion (their melanin-haemoglobin table): the NumPy twin of
``blood_flow_albedo`` in shaders/skin_expression.glsl.
"""

from __future__ import annotations

import numpy as np

HAEMOGLOBIN_ABSORBANCE = (0.033, 1.0, 0.84)  # red, green, blue, relative to green (Prahl, HbO2)
OPTICAL_DEPTH = 0.8  # green's optical depth per unit of haemoglobin change


def blood_flow_albedo(albedo, change) -> np.ndarray:
    """The albedo with ``change`` units more haemoglobin (negative: less), clipped to [0, 1]."""
    albedo = np.asarray(albedo, np.float64)
    change = np.asarray(change, np.float64)[..., None]
    return np.clip(albedo * np.exp(-OPTICAL_DEPTH * change * np.asarray(HAEMOGLOBIN_ABSORBANCE)), 0.0, 1.0)
