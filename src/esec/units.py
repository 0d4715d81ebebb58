"""One scale for numbers in JSON: the library gives similarities, P_F, P_E and thresholds
in percent (the thesis' scale, :data:`PERCENT_KEYS`), every ``--json`` output and
``to_dict(fractions=True)`` gives them, like all shares, as fractions in [0, 1]."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["PERCENT_KEYS", "as_fractions", "tidy_floats"]


#: Keys whose values the library gives on the thesis' percent scale (similarity, P_F,
#: P_E, thresholds); every ``--json`` output gives them, like all shares, as fractions.
PERCENT_KEYS: frozenset[str] = frozenset({
    "similarity", "scores", "prediction_power", "event_prediction_power",
    "prediction_power_mean", "prediction_power_median", "mean_prediction_power",
    "threshold", "floors", "end_scores",
    # esec study analyse: predictability (thesis ch. 5) and each participant's medians
    "predictability_mean", "predictability_median", "predictability_std",
    "human_predictability_median", "person_medians",
})


def as_fractions(doc: Any, scaled: bool = False) -> Any:
    """``doc`` with every number under a key of :data:`PERCENT_KEYS` divided by 100, so
    that all numbers in esec's JSON share one scale: fractions in [0, 1]."""
    if isinstance(doc, dict):
        return {k: as_fractions(v, scaled or k in PERCENT_KEYS) for k, v in doc.items()}
    if isinstance(doc, list):
        return [as_fractions(v, scaled) for v in doc]
    if scaled and isinstance(doc, (int, float)) and not isinstance(doc, bool):
        return doc / 100.0
    return doc


def tidy_floats(doc: Any) -> Any:
    """Every float rounded to 12 significant digits (binary noise: 76.6234 % / 100 prints
    0.766234, not 0.7662340000000001; 1/3 of 100 % prints 0.333333333333)."""
    if isinstance(doc, dict):
        return {k: tidy_floats(v) for k, v in doc.items()}
    if isinstance(doc, (list, tuple)):
        return [tidy_floats(v) for v in doc]
    if isinstance(doc, float) and math.isfinite(doc):
        return float(f"{doc:.12g}")
    return doc
