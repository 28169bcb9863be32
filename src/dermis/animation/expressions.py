"""Facial expressions as the skin sees them: which wrinkles each one folds and how it moves the blood.

A head made for geometry-based animation has its permanent furrows in the model and its expressive folds
("only seen when some facial expressions are formed", along Langer's lines) in a wrinkle map, shown region
by region as the expressions are blended. Blood moves too (Jimenez et al. 2010, "A practical appearance
model for dynamic facial color"): skin that an expression compresses or bunches holds more haemoglobin
(it flushes), skin it stretches is pressed empty (it blanches).

Each region is one channel (RGBA, in this order) of a map: the wrinkle mask says where a region's folds
are, the blood mask where its haemoglobin changes. :func:`region_weights` turns expression weights into
the two vec4s the shader multiplies those masks by. Pure Python and numpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

# The wrinkle mask's channels: horizontal forehead lines (frontalis), vertical frown lines between the
# brows (corrugator, procerus), crow's feet fanning from the eyes' outer corners (orbicularis oculi), and
# the fold from the nose's wing past the mouth's corner (zygomaticus, levator labii).
WRINKLE_REGIONS = ("forehead", "glabella", "crows_feet", "nasolabial")

# The blood mask's channels:
#   forehead  - brow to hairline, the glabella with it: compressed (flushes) when the brows rise or frown;
#   cheeks    - the malar fat pads under the eyes: they bunch up (flush) in a smile or a squint;
#   perioral  - the skin round the lips and the lips: stretched (blanches) by a smile or an open jaw;
#   chin      - the chin and the jaw's front: stretched over the mandible (blanches) when the jaw opens.
BLOOD_REGIONS = ("forehead", "cheeks", "perioral", "chin")


@dataclass(frozen=True)
class Expression:
    """One expression: its name (the morph target's), what it is, and its rows of the two region tables.

    ``wrinkles[k]``: how much it folds WRINKLE_REGIONS[k], 0..1. ``blood[k]``: the change of haemoglobin
    it causes in BLOOD_REGIONS[k], as a fraction of the skin's own (+ flushing, - blanching).
    """

    name: str
    doc: str
    wrinkles: tuple[float, float, float, float]
    blood: tuple[float, float, float, float]

    def __post_init__(self):
        if len(self.wrinkles) != len(WRINKLE_REGIONS) or len(self.blood) != len(BLOOD_REGIONS):
            raise ValueError(f"expression {self.name!r}: wrinkles and blood need one value a region (4 each)")
        if not all(0.0 <= w <= 1.0 for w in self.wrinkles):
            raise ValueError(f"expression {self.name!r}: wrinkle amounts are 0..1, got {self.wrinkles}")


def region_weights(expressions: Iterable[Expression],
                   weights: Mapping[str, float]) -> tuple:
    """The wrinkle and blood vec4s of expressions blended at ``weights`` (name -> weight; missing = 0):
    the sum of weight times each table row, the wrinkles clamped to [0, 1] (a fold is there or not;
    blood changes add up). A name that is none of the expressions' is refused (a typo would do nothing)."""
    import numpy as np

    expressions = tuple(expressions)
    unknown = set(weights) - {e.name for e in expressions}
    if unknown:
        raise ValueError(f"no expression named {', '.join(sorted(unknown))}")
    wrinkle, blood = np.zeros(4), np.zeros(4)
    for e in expressions:
        w = float(weights.get(e.name, 0.0))
        wrinkle += w * np.asarray(e.wrinkles, np.float64)
        blood += w * np.asarray(e.blood, np.float64)
    return np.clip(wrinkle, 0.0, 1.0), blood
