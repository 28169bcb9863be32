"""The default head's expressions: what each folds (its wrinkle regions, 0..1) and how it moves the blood (its
blood regions' haemoglobin change), in animation/expressions.py's region orders. A table of its own, free of
numpy, so that `dermis info` lists it without loading the head (default_head_expressions makes the shapes).
"""

from __future__ import annotations

from ..animation.expressions import Expression

#                   wrinkles: forehead, glabella, crows_feet, nasolabial; blood: forehead, cheeks, perioral, chin
DEFAULT_EXPRESSIONS = (
    Expression("brow_raise", "the brows raised (surprise): horizontal forehead lines, the folded forehead flushed",
               (1.0, 0.0, 0.1, 0.0), (0.35, 0.0, 0.0, 0.0)),
    Expression("frown", "the brows drawn down and together: vertical lines between them, which flush",
               (0.0, 1.0, 0.15, 0.0), (0.3, 0.0, 0.0, 0.0)),
    Expression("smile", "a broad smile: crow's feet, deep nasolabial folds, flushed cheeks, the lips stretched pale",
               (0.0, 0.0, 0.7, 1.0), (0.0, 0.5, -0.3, -0.1)),
    Expression("jaw_open", "the jaw dropped with the lips together: the chin and round the lips stretched pale",
               (0.1, 0.0, 0.0, 0.3), (0.0, -0.1, -0.4, -0.5)),
    Expression("squint", "the eyes screwed up: crow's feet, the cheeks pushed up and flushed",
               (0.0, 0.25, 1.0, 0.35), (0.0, 0.3, 0.0, 0.0)),
)
EXPRESSION_NAMES = tuple(e.name for e in DEFAULT_EXPRESSIONS)
