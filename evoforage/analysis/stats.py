"""Significance tests shared by the problems' tables: the two-sided Mann–Whitney U test and
Holm's step-down correction (Holm, "A simple sequentially rejective multiple test procedure",
1979)."""

from __future__ import annotations

from typing import Any

import numpy as np

ALPHA = 0.05


def mann_whitney_p(x, y) -> float:
    """The two-sided Mann–Whitney p-value of samples ``x`` and ``y``; 1 when either has fewer
    than two values or both are the same constant (no test can tell them apart)."""
    from scipy.stats import mannwhitneyu

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 2 or len(y) < 2:
        return 1.0
    if np.all(x == x[0]) and np.all(y == y[0]) and x[0] == y[0]:
        return 1.0
    return float(mannwhitneyu(x, y, alternative="two-sided").pvalue)


def holm(pvalues: dict[Any, float], alpha: float = ALPHA) -> dict[Any, bool]:
    """Holm–Bonferroni: which hypotheses of the family ``pvalues`` are rejected at ``alpha``."""
    items = sorted(pvalues.items(), key=lambda kv: kv[1])
    m = len(items)
    out = {k: False for k in pvalues}
    for i, (k, p) in enumerate(items):
        if p <= alpha / (m - i):
            out[k] = True
        else:
            break
    return out
