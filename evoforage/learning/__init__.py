"""Learning from demonstration helpers: unlearning noisy samples with corrective samples.

    from evoforage.learning import make_learner, unlearn
    result = unlearn(make_learner("1nn"), X, y, Xc, yc, flavour="metric")
    result.removed, result.model

The table protocol is :mod:`evoforage.learning.table`; the CLI is
:func:`evoforage.learning.cli.register` (``unlearn table``).
"""

from __future__ import annotations

from .unlearning import (FLAVOURS, LEARNER_TITLES, LEARNERS, UnlearningParams, UnlearningResult,
                         blamed_samples, label_support, make_learner, metric_noise,
                         nonmetric_noise, unlearn)

__all__ = ["FLAVOURS", "LEARNER_TITLES", "LEARNERS", "UnlearningParams", "UnlearningResult",
           "blamed_samples", "label_support", "make_learner", "metric_noise", "nonmetric_noise",
           "unlearn"]
