"""The slip label's two thresholds, and the label of one stance (thesis 4.1).

They live here, in the interfaces package every other package depends on, so the recorder
(which colours footholds by slip as it records) and the learning contract
(`foothold_learning.contract`, which re-exports them) read one definition without the
recorder importing anything downstream of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

LOADED_CONTACT_FORCE_N = 10.0  # a stance foot carries ~60-120 N, a brushing swing foot 1-7 N
HEAVY_SLIP_BOUNDARY_M = 0.02  # thesis 4.1: little slip <= 2 cm < heavy slip


def stance_slip_m(
    forces_n: Sequence[Sequence[float]],
    positions_m: Sequence[Sequence[float]],
    threshold_n: float = LOADED_CONTACT_FORCE_N,
) -> float:
    """Slip of one stance: |positions[last] - positions[first]| between its first and last
    samples whose contact force is at least threshold_n (all samples if none is); NaN if
    the stance has no sample. `foothold_learning.contract.loaded_bounds` is the same rule
    for many stances at once.
    """
    loaded = [i for i, force in enumerate(forces_n) if math.hypot(*force) >= threshold_n]
    if not loaded:
        if not len(positions_m):
            return math.nan
        loaded = [0, len(positions_m) - 1]
    first, last = positions_m[loaded[0]], positions_m[loaded[-1]]
    return math.dist(first, last)
