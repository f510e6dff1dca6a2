"""Foothold selection for the crawl (thesis Outlook 5.1): score candidates, pick one.

Plain Python: before each swing the gait hands a `SwingContext` to a `FootholdSelector`, which
1. proposes a square grid of candidates around the nominal foothold (`radius_m`, `spacing_m`;
   7 x 7 at 2 cm by default) and keeps those inside the disc of that radius,
2. drops candidates out of the leg's reach (further than `reach_m` from the leg's nominal
   stance point under the current trunk) and those that would break the static-stability
   margin of the coming support triangles (the next two swings' triangles, each of which
   contains the new foothold, must keep an inradius of at least `support_margin_m`),
3. asks a scorer function for the predicted slip of the rest (world-frame foot-ball centres,
   heading), and
4. takes the candidate with the lowest `slip + distance_cost_per_m * distance to nominal`.
   The cost (0.1 m of slip per metre, i.e. 1 mm per centimetre) only breaks near-ties: a
   step edge predicted at 1-3 cm of slip is worth a detour of several centimetres.
The nominal foothold is always a candidate, so with a constant scorer the nominal wins.
When the scorer fails or leaves nothing valid, the nominal foothold is kept (and counted).
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from foothold_sim.errors import GaitError
from foothold_sim.robot_description import FOOT_IDS

# A scorer: (foot id, heading rad, (N, 2) world xy) -> (slip m (N,), valid (N,) bool). A scorer
# that also takes a keyword `state` (a SwingState or None) gets the robot's state at the swing.
Scorer = Callable[..., tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class SwingState:
    """The robot when a swing starts, for scorers that read it (world frame)."""

    body_quaternion_xyzw: np.ndarray  # (4,) trunk orientation
    feet_xyz: np.ndarray  # (4, 3) foot-ball centres, m, in FOOT_IDS order


def takes_state(scorer: Scorer) -> bool:
    """True when the scorer accepts the keyword `state` (or any keyword)."""
    try:
        parameters = inspect.signature(scorer).parameters.values()
    except (TypeError, ValueError):  # a builtin without a signature: the plain form
        return False
    return any(p.name == 'state' or p.kind is p.VAR_KEYWORD for p in parameters)


@dataclass(frozen=True)
class SelectionConfig:
    """Candidate grid, limits and cost weight; units in the names."""

    radius_m: float = 0.06  # grid half-width: 7 x 7 at 2 cm
    spacing_m: float = 0.02
    distance_cost_per_m: float = 0.1  # metres of predicted slip per metre from nominal
    reach_m: float = 0.15  # from the leg's nominal stance point under the trunk (max stride 0.16)
    support_margin_m: float = 0.04  # the gait's static margin (GaitConfig.support_margin_m)

    def validate(self) -> None:
        """Raise GaitError when the grid cannot be built."""
        if not (
            self.spacing_m > 0.0
            and self.radius_m >= 0.0
            and self.reach_m > 0.0
            and self.distance_cost_per_m >= 0.0
            and self.support_margin_m >= 0.0
        ):
            raise GaitError(
                f'invalid SelectionConfig {self}: spacing and reach must be > 0, '
                'the other values >= 0'
            )


@dataclass(frozen=True)
class SwingContext:
    """What the gait knows when a swing starts (world frame, m and rad)."""

    leg: int  # index into FOOT_IDS
    nominal_xy: np.ndarray  # (2,) the gait's own foothold
    heading_rad: float
    feet_xy: np.ndarray  # (4, 2) current foot positions
    stance_point_xy: np.ndarray  # (2,) the leg's nominal stance point under the trunk now
    next_legs: tuple[int, ...]  # the legs that swing next, in order
    feet_xyz: np.ndarray | None = None  # (4, 3) foot-ball centres, m (None: not known)
    body_quaternion_xyzw: np.ndarray | None = None  # (4,) trunk orientation (None: not known)

    def robot_state(self) -> SwingState | None:
        """The state a state-reading scorer gets, or None when the gait did not give it."""
        if self.feet_xyz is None or self.body_quaternion_xyzw is None:
            return None
        return SwingState(
            np.asarray(self.body_quaternion_xyzw, dtype=np.float64).reshape(4),
            np.asarray(self.feet_xyz, dtype=np.float64).reshape(4, 3),
        )


@dataclass
class Selection:
    """One decision: the chosen foothold and what it cost."""

    chosen_xy: np.ndarray
    nominal_xy: np.ndarray
    candidates: int
    scored: int
    chosen_slip_m: float
    nominal_slip_m: float
    latency_s: float
    fallback: str = ''  # why the nominal was kept without scoring ('' when scored)


def candidate_offsets(config: SelectionConfig) -> np.ndarray:
    """(K, 2) grid offsets within the disc of radius_m, nominal (0, 0) first."""
    n = int(math.floor(config.radius_m / config.spacing_m + 1e-9))
    steps = np.arange(-n, n + 1) * config.spacing_m
    dx, dy = np.meshgrid(steps, steps)
    offsets = np.column_stack((dx.ravel(), dy.ravel()))
    offsets = offsets[np.hypot(offsets[:, 0], offsets[:, 1]) <= config.radius_m + 1e-9]
    order = np.argsort(np.hypot(offsets[:, 0], offsets[:, 1]), kind='stable')
    return offsets[order]


def inradius(tri: np.ndarray) -> np.ndarray:
    """Inradius (m) of triangles (..., 3, 2): twice the area over the perimeter."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    area2 = np.abs(
        (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
        - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
    )
    perimeter = (
        np.linalg.norm(b - c, axis=-1)
        + np.linalg.norm(c - a, axis=-1)
        + np.linalg.norm(a - b, axis=-1)
    )
    return area2 / np.maximum(perimeter, 1e-12)


@dataclass
class FootholdSelector:
    """Choose footholds with a scorer; keeps a log of its decisions for the benchmark."""

    scorer: Scorer
    config: SelectionConfig = field(default_factory=SelectionConfig)
    history: list[Selection] = field(default_factory=list)

    def __post_init__(self) -> None:
        """Check the config and build the candidate offsets once."""
        self.config.validate()
        self._offsets = candidate_offsets(self.config)
        self._with_state = takes_state(self.scorer)

    def feasible(self, context: SwingContext) -> np.ndarray:
        """(K, 2) candidates that are in reach and keep the coming support triangles stable."""
        c = self.config
        points = context.nominal_xy[None, :] + self._offsets
        keep = np.hypot(*(points - context.stance_point_xy).T) <= c.reach_m
        for next_leg in context.next_legs[:2]:
            if next_leg == context.leg:
                continue
            support = [leg for leg in range(4) if leg != next_leg]
            tri = np.repeat(context.feet_xy[support][None], len(points), axis=0)
            tri[:, support.index(context.leg)] = points
            keep &= inradius(tri) >= c.support_margin_m
        feasible = points[keep]
        if not keep[0]:  # the nominal stays a fallback candidate: the gait could reach it anyway
            feasible = np.vstack((context.nominal_xy, feasible))
        return feasible

    def __call__(self, context: SwingContext) -> np.ndarray:
        """The chosen foothold xy (2,) for this swing."""
        points = self.feasible(context)
        started = time.perf_counter()
        try:
            foot = FOOT_IDS[context.leg]
            if self._with_state:
                state = context.robot_state()
                slip, valid = self.scorer(foot, context.heading_rad, points, state=state)
            else:
                slip, valid = self.scorer(foot, context.heading_rad, points)
            slip = np.asarray(slip, dtype=np.float64).reshape(-1)
            valid = np.asarray(valid, dtype=bool).reshape(-1) & np.isfinite(slip)
            reason = '' if valid.size == len(points) else 'scorer answered a wrong count'
        except Exception as err:  # noqa: BLE001 - a failed scorer must not stop the robot
            slip, valid, reason = (
                np.full(len(points), np.nan),
                np.zeros(len(points), bool),
                f'scorer failed: {err}',
            )
        latency = time.perf_counter() - started
        if reason or not valid.any():
            choice = 0
            reason = reason or 'no valid candidate'
        else:
            cost = slip + self.config.distance_cost_per_m * np.hypot(
                *(points - context.nominal_xy).T
            )
            cost[~valid] = np.inf
            choice = int(np.argmin(cost))
        nominal_slip = float(slip[0]) if valid.size and valid[0] else math.nan
        chosen_slip = float(slip[choice]) if valid.size > choice and valid[choice] else math.nan
        self.history.append(
            Selection(
                points[choice].copy(),
                context.nominal_xy.copy(),
                len(self._offsets),
                int(valid.sum()),
                chosen_slip,
                nominal_slip,
                latency,
                reason,
            )
        )
        return points[choice].copy()
