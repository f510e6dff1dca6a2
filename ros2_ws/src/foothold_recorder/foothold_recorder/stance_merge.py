"""One foothold per stance for recordings cut at every contact change (formats 1 and 2).

Those recorders closed a foothold at every lost contact, so a foot flickering at an edge made
many. `one_foothold_per_stance` joins the segments of one stance by the stance rule of
foothold_msgs_py.stance; on a recording that already follows it (format 3) it changes nothing,
because consecutive stances of a foot are at least STANCE_MIN_AIR_S apart.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from foothold_msgs_py.stance import merge_groups
from foothold_recorder.recording import FOOTHOLD_ARRAYS, Foothold, Recording


def _joined(parts: list[Foothold]) -> Foothold:
    """The segments of one stance as one foothold (index and touchdown of the first)."""
    first, last = parts[0], parts[-1]
    arrays = {name: np.concatenate([getattr(p, name) for p in parts]) for name in FOOTHOLD_ARRAYS}
    centres = [p.foot_centre for p in parts]
    centre = None if any(c is None for c in centres) else np.concatenate(centres)
    return replace(
        first,
        **arrays,
        liftoff_observed=last.liftoff_observed,
        foot_centre=centre,
    )


def one_foothold_per_stance(recording: Recording) -> Recording:
    """The recording with contact segments of one stance joined into one foothold."""
    footholds = recording.footholds
    groups = merge_groups(
        [f.foot_id for f in footholds],
        [float(f.timestamps[0]) if f.n_samples else np.nan for f in footholds],
        [float(f.timestamps[-1]) if f.n_samples else np.nan for f in footholds],
    )
    if len(groups) == len(footholds):
        return recording
    merged = tuple(
        footholds[g[0]] if len(g) == 1 else _joined([footholds[i] for i in g]) for g in groups
    )
    return replace(recording, footholds=merged)
