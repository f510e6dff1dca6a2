"""What one foothold is: one stance phase of one foot, from touchdown to lift-off.

The state stream says per sample whether a foot touches the terrain, not which gait phase it
is in. A foot at a stone edge or on a step rim loses and regains contact for a few
milliseconds while it stands; counted as touchdowns, one stance becomes tens of footholds.
The crawl (foothold_sim.gait) keeps a swinging foot in the air for at least
`touchdown_min_phase * swing_duration_s` = 0.6 * 0.3 s = 0.18 s before it accepts a
touchdown, so a contact gap shorter than STANCE_MIN_AIR_S cannot be a swing: it is flicker
within one stance, and the stance goes on. A stance ends at its last contact sample before a
gap of at least STANCE_MIN_AIR_S.

This is the one definition: the recorder segments live streams and bags with `StanceTracker`,
the dataset builder merges the contact segments of recordings written before it
(`merge_groups`), and walk-eval counts footholds through both. A test holds STANCE_MIN_AIR_S
below the gait's shortest swing.
"""

from __future__ import annotations

from collections.abc import Sequence

# A contact gap at least this long is a swing (s); shorter gaps are flicker within a stance.
STANCE_MIN_AIR_S = 0.15

# What a foot's sample does to its stance (StanceTracker.step).
OPEN = 'open'  # touchdown: a new stance starts with this sample
CONTINUE = 'continue'  # in contact, the open stance goes on (flicker gaps included)
GAP = 'gap'  # not in contact, but too briefly to end the stance
CLOSE = 'close'  # lift-off confirmed: the open stance ended at its last contact sample
AIR = 'air'  # not in contact and no stance is open


def continues_stance(gap_s: float, min_air_s: float = STANCE_MIN_AIR_S) -> bool:
    """True when a contact gap of `gap_s` (last contact to next contact) is within one stance."""
    return gap_s < min_air_s


class StanceTracker:
    """Per-foot stance state of a sample stream: call `step` once per foot and sample."""

    __slots__ = ('_last_contact_s', '_min_air_s')

    def __init__(self, min_air_s: float = STANCE_MIN_AIR_S) -> None:
        """`min_air_s`: the shortest contact gap that ends a stance (STANCE_MIN_AIR_S)."""
        self._min_air_s = min_air_s
        self._last_contact_s: dict[str, float] = {}  # foot -> last contact of its open stance

    def step(self, foot_id: str, time_s: float, in_contact: bool) -> str:
        """What this sample does: OPEN, CONTINUE, GAP, CLOSE or AIR (module constants)."""
        last = self._last_contact_s.get(foot_id)
        if in_contact:
            self._last_contact_s[foot_id] = time_s
            return OPEN if last is None else CONTINUE
        if last is None:
            return AIR
        if continues_stance(time_s - last, self._min_air_s):
            return GAP
        del self._last_contact_s[foot_id]
        return CLOSE

    def in_contact_now(self, foot_id: str, time_s: float) -> bool:
        """True when the foot's open stance had contact at `time_s` (its latest sample)."""
        return self._last_contact_s.get(foot_id) == time_s

    def is_open(self, foot_id: str) -> bool:
        """True while the foot has an open stance (in contact or in a flicker gap)."""
        return foot_id in self._last_contact_s


def merge_groups(
    foot_ids: Sequence[str],
    first_times_s: Sequence[float],
    last_times_s: Sequence[float],
    min_air_s: float = STANCE_MIN_AIR_S,
) -> list[list[int]]:
    """Group contact segments (in index order) into stances: lists of segment indices.

    Segment i of a foot joins the stance of that foot's previous segment when the gap from
    that segment's last sample to its own first sample continues the stance; the rule is
    `StanceTracker`'s, applied after the fact to segments cut at every contact change.
    """
    groups: list[list[int]] = []
    open_group: dict[str, tuple[int, float]] = {}  # foot -> (its group, last contact time)
    for i, (foot, first, last) in enumerate(zip(foot_ids, first_times_s, last_times_s)):
        previous = open_group.get(foot)
        if previous is not None and continues_stance(first - previous[1], min_air_s):
            groups[previous[0]].append(i)
            open_group[foot] = (previous[0], last)
        else:
            groups.append([i])
            open_group[foot] = (len(groups) - 1, last)
    return groups
