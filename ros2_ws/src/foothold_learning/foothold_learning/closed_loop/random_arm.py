"""The `random` arm of walk-eval: a candidate drawn at random from the selector's feasible set.

It moves footholds as often as a scorer does but knows nothing of the terrain, so it measures
the cost of moving at all: a learned arm has to beat it before its choices mean anything.
Scores are uniform on [0, RANDOM_SCORE_SPAN_M), far wider than the selector's distance cost
(at most 6 mm at 6 cm), so every feasible candidate is about equally likely. The generator is
seeded by the trial: the same trial makes the same draws on any worker.
"""

from __future__ import annotations

import numpy as np

from foothold_learning import contract

RANDOM_ARM = 'random'
RANDOM_SCORE_SPAN_M = 1.0


def random_predictor(seed: int):
    """predict(patches) -> uniform random 'slips', one per patch, from a seeded generator."""
    rng = np.random.default_rng([int(seed), 0x52414E44])  # 'RAND': apart from physics seeds

    def predict(patches: contract.FootholdPatches) -> np.ndarray:
        return rng.uniform(0.0, RANDOM_SCORE_SPAN_M, size=len(patches.heightmap))

    return predict
