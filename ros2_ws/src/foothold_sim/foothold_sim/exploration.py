"""Footholds where a planner would step: exploration, and the log of every swing's target.

`Explorer` is a gait foothold selector (foothold_sim.foothold_selection) that sends each swing
to a seeded random candidate of the selector's grid within `radius_m` of the nominal foothold,
among the candidates that pass the selector's reach and support filters: the data then cover
the footholds a planner with that grid could choose, not only the crawl's own. Radius 0 is not
an explorer at all: the gait keeps its nominal footholds and no random number is drawn.

`ExploreAround` puts exploration on top of another chooser (a scorer's selector): the random
candidate is drawn around the foothold that chooser picked, so the data lie where that planner
steps and around it.

`TargetLog` wraps whatever chooses the footholds (nothing, an Explorer, a scorer's selector)
and keeps each swing's nominal and commanded foothold for the recorder (topic swing_target).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from foothold_sim.errors import GaitError
from foothold_sim.foothold_selection import FootholdSelector, SelectionConfig, SwingContext
from foothold_sim.robot_description import FOOT_IDS

# The largest radius: the selector's reach (candidates further from the leg's stance point
# are out of reach whatever the grid).
MAX_EXPLORE_RADIUS_M = SelectionConfig().reach_m


def explore_radius_problem(radius_m: float) -> str | None:
    """Why `radius_m` cannot be an explore radius (None if it can), with what to pass."""
    if not (math.isfinite(radius_m) and radius_m >= 0.0):
        return f'explore radius {radius_m} m must be a number >= 0 (0 = nominal footholds)'
    if radius_m > MAX_EXPLORE_RADIUS_M:
        return (
            f"explore radius {radius_m} m is larger than the foothold selector's reach "
            f'{MAX_EXPLORE_RADIUS_M} m (SelectionConfig.reach_m); use at most '
            f'{MAX_EXPLORE_RADIUS_M} m'
        )
    return None


def run_seed(seed: int, x_m: float, y_m: float, yaw_rad: float) -> int:
    """The exploration seed of one run: from the simulator seed and the run's start pose.

    Placements are a function of (campaign seed, run index), so a run explores the same
    footholds on whichever worker and after whichever runs it is walked.
    """
    words = struct.unpack('<6I', struct.pack('<3d', x_m, y_m, yaw_rad))
    sequence = np.random.SeedSequence([int(seed) & 0xFFFFFFFF, *words])
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def _no_scorer(foot_id: str, heading_rad: float, xy: np.ndarray) -> tuple:
    """The grid's filters need no scorer."""
    raise GaitError('the explorer does not score candidates')


class Explorer:
    """Gait foothold selector: a seeded random grid candidate that passes the filters."""

    def __init__(
        self, radius_m: float, seed: int = 0, config: SelectionConfig | None = None
    ) -> None:
        """Candidates of `config`'s grid (spacing, reach, margin) within `radius_m`."""
        problem = explore_radius_problem(radius_m)
        if problem is not None:
            raise GaitError(problem)
        self.radius_m = radius_m
        self._grid = FootholdSelector(
            _no_scorer, replace(config or SelectionConfig(), radius_m=radius_m)
        )
        self.fallbacks = 0  # swings with no candidate passing the filters: nominal kept
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        """Start the random choices of a new run."""
        self._rng = np.random.default_rng(seed)

    def __call__(self, context: SwingContext) -> np.ndarray:
        """The commanded foothold xy (2,) of this swing."""
        points, keep = self._grid.filtered(context)
        choices = np.flatnonzero(keep)
        if choices.size == 0:
            self.fallbacks += 1
            return context.nominal_xy.copy()
        return points[choices[int(self._rng.integers(choices.size))]].copy()


class ExploreAround:
    """Gait foothold selector: `explorer`'s random candidate around `inner`'s choice."""

    def __init__(
        self, inner: Callable[[SwingContext], np.ndarray] | None, explorer: Explorer
    ) -> None:
        """`inner` None explores around the nominal foothold (as `explorer` alone does)."""
        self.inner = inner
        self.explorer = explorer

    def __call__(self, context: SwingContext) -> np.ndarray:
        """The commanded foothold xy (2,) of this swing."""
        if self.inner is None:
            return self.explorer(context)
        chosen = np.asarray(self.inner(context), dtype=np.float64).reshape(2)
        return self.explorer(replace(context, nominal_xy=chosen))


@dataclass(frozen=True)
class SwingTarget:
    """One swing's footholds (world xy, m) as the gait chose it."""

    foot_id: str
    nominal_xy: tuple[float, float]
    commanded_xy: tuple[float, float]


class TargetLog:
    """Wraps the gait's foothold chooser (None = nominal) and logs every swing's targets."""

    def __init__(self, inner: Callable[[SwingContext], np.ndarray] | None = None) -> None:
        self.inner = inner
        self._pending: list[SwingTarget] = []

    def __call__(self, context: SwingContext) -> np.ndarray:
        """The inner chooser's foothold (the nominal one, unchanged, without one)."""
        nominal = context.nominal_xy.copy()
        chosen = nominal.copy() if self.inner is None else np.asarray(self.inner(context))
        self._pending.append(
            SwingTarget(
                FOOT_IDS[context.leg],
                (float(nominal[0]), float(nominal[1])),
                (float(chosen[0]), float(chosen[1])),
            )
        )
        return chosen

    def drain(self) -> list[SwingTarget]:
        """The swings started since the last call, in order."""
        out, self._pending = self._pending, []
        return out
