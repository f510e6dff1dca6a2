"""Terrain families where a foothold can be clearly wrong: stepping stones, trenches, stairs.

Each family is a frozen config with its difficulty in metres, a ladder of levels (`LADDERS`),
a validity range per parameter and a fit check against the terrain's size and resolution.
`thesis` (the rough terrain of foothold_sim.terrain) is the default family and is not
described here: a terrain without a family config is a thesis terrain.

Walking direction: the robot supervisor starts every run on a rim around the terrain centre
facing the centre (walk-eval starts on the rim's -x side walking along +x), so every run walks
radially. Trenches and stairs are rings around the terrain centre: every walk toward (and past)
the centre crosses them at right angles, wherever on the rim it starts. Stepping stones are
laid out the same in every direction.

Lengths are rounded to whole pixels (1 cm at the default resolution), so a 6 cm gap is exactly
6 pixels wide in the height image. Heights start at 0 (gap and trench floors, the lowest step).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from foothold_sim.errors import TerrainConfigError

FAMILY_THESIS = 'thesis'
FAMILY_STONES = 'stones'
FAMILY_GAPS = 'gaps'
FAMILY_STAIRS = 'stairs'
FAMILIES = (FAMILY_THESIS, FAMILY_STONES, FAMILY_GAPS, FAMILY_STAIRS)
# RobotParams.foot_radius_m (foothold_sim.robot_description): 2.5 cm ball. Not imported so
# this module stays plain numpy; test_terrain_families checks the two agree.
FOOT_DIAMETER_M = 0.05
MAX_DEPTH_M = 0.3  # deeper than this is a wall or a cliff for a 0.34 m tall crawl
MAX_FLIGHT_M = 1.0  # a flight of stairs climbing more than this is a tower for this robot
# A walk from the rim to the centre must meet the pattern at least this many times.
MIN_PERIODS_IN_HALF_SIDE = 2
# Rungs of every ladder: the family's main difficulty in metres, level 1 first.
LADDER_M = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)


@dataclass(frozen=True)
class StonesConfig:
    """Flat-topped rectangular stones of random size, separated by gaps of one width.

    Stones lie in columns along y; each column's width (along x) and each stone's length
    (along y) is drawn uniformly from [stone_min_m, stone_max_m], so neighbouring columns are
    staggered. The straight gaps between columns run along y: across walk-eval's +x walk.
    The gap floor lies `gap_depth_m` below the lowest stone top; each stone top is raised by
    a uniform draw in [0, top_jitter_m].
    """

    FAMILY: ClassVar[str] = FAMILY_STONES
    LADDER_PARAM: ClassVar[str] = 'gap_m'
    RANGES: ClassVar[dict[str, tuple[float, float]]] = {
        'gap_m': (0.01, 0.30),
        'gap_depth_m': (0.01, MAX_DEPTH_M),
        'stone_min_m': (FOOT_DIAMETER_M, 2.0),  # a stone smaller than the ball cannot hold it
        'stone_max_m': (FOOT_DIAMETER_M, 2.0),
        'top_jitter_m': (0.0, 0.10),
    }

    gap_m: float = 0.06
    gap_depth_m: float = 0.12
    stone_min_m: float = 0.15
    stone_max_m: float = 0.30
    top_jitter_m: float = 0.0
    level: int | None = None

    def label(self) -> str:
        """Short difficulty label, e.g. 'stones L3 gap 6 cm'."""
        return _label(self, f'gap {_cm(self.gap_m)}')

    def fit_problems(self, half_side_m: float, resolution_m: float) -> list[str]:
        """What keeps this config off a terrain of that half side and resolution."""
        problems = []
        if self.stone_max_m < self.stone_min_m:
            problems.append(
                f'stone_max_m={self.stone_max_m} is below stone_min_m={self.stone_min_m}'
            )
        period = self.stone_max_m + self.gap_m
        problems += _fit_periods('a stone and its gap', period, half_side_m)
        lengths = {'gap_m': self.gap_m, 'stone_min_m': self.stone_min_m}
        problems += _fit_pixels(lengths, resolution_m)
        return problems

    def heights(self, rng: np.random.Generator, size_px: int, resolution_m: float) -> np.ndarray:
        """Heights (float64, min 0) of a size_px x size_px terrain."""
        gap = _px(self.gap_m, resolution_m)
        lo, hi = _px(self.stone_min_m, resolution_m), _px(self.stone_max_m, resolution_m)
        top = float(self.gap_depth_m)
        heights = np.zeros((size_px, size_px), dtype=np.float64)
        row = -int(rng.integers(0, hi + gap))  # random phase: the layout does not start at 0
        while row < size_px:
            depth = int(rng.integers(lo, hi + 1))
            band = slice(max(row, 0), max(min(row + depth, size_px), 0))
            col = -int(rng.integers(0, hi + gap))
            while col < size_px:
                length = int(rng.integers(lo, hi + 1))
                raise_m = float(rng.uniform(0.0, self.top_jitter_m)) if self.top_jitter_m else 0.0
                heights[band, max(col, 0) : max(min(col + length, size_px), 0)] = top + raise_m
                col += length + gap
            row += depth + gap
        return np.ascontiguousarray(heights.T)  # rows of the drawing are columns along y


@dataclass(frozen=True)
class GapsConfig:
    """Trenches of one width on rings around the terrain centre, across every radial walk.

    Solid ground between trenches is `spacing_m` wide, each band drawn uniformly within
    +-spacing_jitter of it; the innermost disc has a random radius in [0.5, 1] x spacing_m.
    The trench floor lies `gap_depth_m` below the ground.
    """

    FAMILY: ClassVar[str] = FAMILY_GAPS
    LADDER_PARAM: ClassVar[str] = 'gap_m'
    RANGES: ClassVar[dict[str, tuple[float, float]]] = {
        'gap_m': (0.01, 0.50),
        'gap_depth_m': (0.01, MAX_DEPTH_M),
        'spacing_m': (FOOT_DIAMETER_M, 5.0),
        'spacing_jitter': (0.0, 0.9),
    }

    gap_m: float = 0.06
    gap_depth_m: float = 0.12
    spacing_m: float = 0.40
    spacing_jitter: float = 0.25
    level: int | None = None

    def label(self) -> str:
        """Short difficulty label, e.g. 'gaps L3 6 cm wide'."""
        return _label(self, f'{_cm(self.gap_m)} wide')

    def fit_problems(self, half_side_m: float, resolution_m: float) -> list[str]:
        """What keeps this config off a terrain of that half side and resolution."""
        period = self.spacing_m * (1.0 + self.spacing_jitter) + self.gap_m
        problems = _fit_periods('a trench and its solid band', period, half_side_m)
        low_spacing = self.spacing_m * (1.0 - self.spacing_jitter)
        problems += _fit_pixels({'gap_m': self.gap_m, 'spacing_m': low_spacing}, resolution_m)
        if low_spacing < FOOT_DIAMETER_M:
            problems.append(
                f'spacing_m * (1 - spacing_jitter) = {low_spacing:.3f} m is narrower than the '
                f'{FOOT_DIAMETER_M} m ball foot'
            )
        return problems

    def heights(self, rng: np.random.Generator, size_px: int, resolution_m: float) -> np.ndarray:
        """Heights (float64, min 0) of a size_px x size_px terrain."""
        radius = _radius_px(size_px)
        edges = [float(rng.uniform(0.5, 1.0)) * self.spacing_m / resolution_m]
        width = _px(self.gap_m, resolution_m)
        limit = float(radius.max()) + 1.0
        while edges[-1] < limit:  # alternating trench start, trench end, next trench start...
            edges.append(edges[-1] + width)
            jitter = self.spacing_jitter
            band = self.spacing_m * float(rng.uniform(1.0 - jitter, 1.0 + jitter))
            edges.append(edges[-1] + max(band / resolution_m, 1.0))
        index = np.searchsorted(np.asarray(edges), radius, side='right')
        in_trench = index % 2 == 1  # between an even edge (start) and the next odd one (end)
        return np.where(in_trench, 0.0, float(self.gap_depth_m))


@dataclass(frozen=True)
class StairsConfig:
    """Concentric steps around the terrain centre: up `flight_steps` steps, then down again.

    Each ring (tread) is `tread_m` wide; along any radial walk the height climbs flight_steps
    steps of `step_m`, descends as many, and repeats, so every run meets flights up and down.
    The ring where the pattern starts is random.
    """

    FAMILY: ClassVar[str] = FAMILY_STAIRS
    LADDER_PARAM: ClassVar[str] = 'step_m'
    RANGES: ClassVar[dict[str, tuple[float, float]]] = {
        'step_m': (0.01, MAX_DEPTH_M),
        'tread_m': (FOOT_DIAMETER_M, 5.0),
        'flight_steps': (1, 20),
    }

    step_m: float = 0.06
    tread_m: float = 0.30
    flight_steps: int = 3
    level: int | None = None

    def label(self) -> str:
        """Short difficulty label, e.g. 'stairs L3 6 cm steps'."""
        return _label(self, f'{_cm(self.step_m)} steps')

    def fit_problems(self, half_side_m: float, resolution_m: float) -> list[str]:
        """What keeps this config off a terrain of that half side and resolution."""
        problems = []
        if int(self.flight_steps) != self.flight_steps:
            problems.append(f'flight_steps={self.flight_steps} must be a whole number')
        if self.flight_steps * self.step_m > MAX_FLIGHT_M + 1e-9:
            problems.append(
                f'a flight of {self.flight_steps} steps of {self.step_m:g} m climbs '
                f'{self.flight_steps * self.step_m:.2f} m, more than {MAX_FLIGHT_M} m'
            )
        # MIN_PERIODS_IN_HALF_SIDE flights: the walk to the centre meets one up and one down
        flight = self.flight_steps * self.tread_m
        problems += _fit_periods(f'a flight of {self.flight_steps} steps', flight, half_side_m)
        return problems + _fit_pixels({'tread_m': self.tread_m}, resolution_m)

    def heights(self, rng: np.random.Generator, size_px: int, resolution_m: float) -> np.ndarray:
        """Heights (float64, min 0) of a size_px x size_px terrain."""
        n = int(self.flight_steps)
        tread = _px(self.tread_m, resolution_m)
        ring = np.floor(_radius_px(size_px) / tread).astype(np.int64) + int(rng.integers(0, 2 * n))
        phase = ring % (2 * n)
        steps = np.where(phase <= n, phase, 2 * n - phase)  # 0, 1, .., n, n-1, .., 1, 0, 1, ..
        return steps.astype(np.float64) * float(self.step_m)


FamilyConfig = StonesConfig | GapsConfig | StairsConfig
FAMILY_CONFIGS: dict[str, type] = {
    FAMILY_STONES: StonesConfig,
    FAMILY_GAPS: GapsConfig,
    FAMILY_STAIRS: StairsConfig,
}
LADDERS: dict[str, tuple[str, tuple[float, ...]]] = {
    name: (cls.LADDER_PARAM, LADDER_M) for name, cls in FAMILY_CONFIGS.items()
}
# Rungs a crawl that chooses its footholds is meant to pass (docs/terrain_format.md gives the
# reasons: 16 cm stride, 2.5 cm ball, 6 cm selection radius, ~8 cm of leg left below stance).
POSSIBLE_LEVELS: dict[str, tuple[int, ...]] = {
    FAMILY_STONES: (1, 2, 3, 4),
    FAMILY_GAPS: (1, 2, 3, 4),
    FAMILY_STAIRS: (1, 2, 3, 4),
}


def family_names() -> tuple[str, ...]:
    """Every family `terrain generate --family` takes, thesis first."""
    return FAMILIES


def family_params(name: str) -> tuple[str, ...]:
    """The parameter names of a family (not its level); thesis has none here."""
    if name == FAMILY_THESIS:
        return ()
    cls = _family_class(name)
    return tuple(f.name for f in dataclasses.fields(cls) if f.name != 'level')


def make_family(
    name: str, level: int | None = None, params: Mapping[str, float] | None = None
) -> FamilyConfig | None:
    """The family config for a name, a ladder level and explicit parameters (None = thesis).

    A level sets the ladder parameter to its rung; giving that parameter too is refused.
    Raises TerrainConfigError naming the problem and the valid choices.
    """
    params = dict(params or {})
    if name == FAMILY_THESIS:
        if level is not None or params:
            given = ', '.join(['level'] * (level is not None) + sorted(params))
            raise TerrainConfigError(
                f'family thesis takes no family parameters (given: {given}); choose '
                f'--family {"/".join(FAMILIES[1:])} for a ladder'
            )
        return None
    cls = _family_class(name)
    known = family_params(name)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise TerrainConfigError(
            f'family {name} has no parameter {", ".join(unknown)}; its parameters are '
            f'{", ".join(known)}'
        )
    if level is not None:
        ladder_param, rungs = LADDERS[name]
        if not (isinstance(level, int) and 1 <= level <= len(rungs)):
            raise TerrainConfigError(
                f'level {level} is not on the {name} ladder; pass --level 1..{len(rungs)} '
                f'({ladder_param} {", ".join(_cm(r) for r in rungs)})'
            )
        if ladder_param in params:
            raise TerrainConfigError(
                f'--level and {ladder_param} both set the {name} difficulty; pass one of them'
            )
        params[ladder_param] = rungs[level - 1]
    family = cls(**params, level=level)
    check_ranges(family)
    return family


def check_ranges(family: FamilyConfig) -> None:
    """TerrainConfigError for a parameter outside its family's valid range."""
    problems = []
    for key, (lo, hi) in family.RANGES.items():
        value = getattr(family, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f'{key}={value!r} must be a number')
        elif not (math.isfinite(value) and lo <= value <= hi):
            problems.append(f'{key}={value:g} must be in [{lo:g}, {hi:g}]')
    if problems:
        raise TerrainConfigError(
            f'{family.FAMILY} terrain: ' + '; '.join(problems) + '. Pick values in range.'
        )


def check_fits(family: FamilyConfig, size_px: int, resolution_m: float) -> None:
    """TerrainConfigError when the family's pattern does not fit that terrain."""
    check_ranges(family)
    half_side_m = (size_px - 1) / 2.0 * resolution_m
    problems = family.fit_problems(half_side_m, resolution_m)
    if problems:
        raise TerrainConfigError(
            f'{family.FAMILY} terrain of {size_px} px at {resolution_m} m: '
            + '; '.join(problems)
            + '. Pass a larger --size-px or smaller family parameters.'
        )


def family_to_dict(family: FamilyConfig | None) -> dict:
    """The sidecar's `family` block: name, level, label and parameters."""
    if family is None:
        return {'name': FAMILY_THESIS, 'level': None, 'label': FAMILY_THESIS, 'params': {}}
    params = {k: v for k, v in dataclasses.asdict(family).items() if k != 'level'}
    return {
        'name': family.FAMILY,
        'level': family.level,
        'label': family.label(),
        'params': params,
    }


def family_from_dict(block: Mapping | None) -> FamilyConfig | None:
    """Inverse of family_to_dict; None or an absent block is a thesis terrain.

    Raises TerrainConfigError for an unknown family or out-of-range parameters.
    """
    if not block or block.get('name', FAMILY_THESIS) == FAMILY_THESIS:
        return None
    name = block.get('name')
    cls = _family_class(name)
    known = {f.name for f in dataclasses.fields(cls)}
    params = {k: v for k, v in dict(block.get('params') or {}).items() if k in known}
    family = cls(**params, level=block.get('level'))
    check_ranges(family)
    return family


def _family_class(name: object) -> type:
    """The config class of a family name, or TerrainConfigError naming the choices."""
    if name not in FAMILY_CONFIGS:
        raise TerrainConfigError(
            f'unknown terrain family {name!r}; choose one of {", ".join(FAMILIES)}'
        )
    return FAMILY_CONFIGS[name]


def _label(family: FamilyConfig, difficulty: str) -> str:
    """'<family> L<level> <difficulty>' plus every other parameter off its default."""
    head = family.FAMILY + (f' L{family.level}' if family.level is not None else '')
    defaults = type(family)()
    extras = [
        f'{key.removesuffix("_m").replace("_", " ")} {_value(getattr(family, key), key)}'
        for key in family.RANGES
        if key != family.LADDER_PARAM and getattr(family, key) != getattr(defaults, key)
    ]
    return ', '.join([f'{head} {difficulty}', *extras])


def _value(value: float, key: str) -> str:
    """A parameter value for a label: centimetres for lengths, plain otherwise."""
    return _cm(value) if key.endswith('_m') else f'{value:g}'


def _cm(value_m: float) -> str:
    """Metres as a short centimetre string: 0.06 -> '6 cm', 0.025 -> '2.5 cm'."""
    return f'{round(value_m * 100.0, 2):g} cm'


def _px(length_m: float, resolution_m: float) -> int:
    """A length in whole pixels (at least 1)."""
    return max(1, int(round(length_m / resolution_m)))


def _radius_px(size_px: int) -> np.ndarray:
    """Distance (px) of every pixel centre from the terrain centre, (size, size)."""
    offsets = np.arange(size_px, dtype=np.float64) - (size_px - 1) / 2.0
    return np.hypot(offsets[:, np.newaxis], offsets[np.newaxis, :])


def _fit_periods(what: str, period_m: float, half_side_m: float) -> list[str]:
    """A problem when fewer than MIN_PERIODS_IN_HALF_SIDE periods fit in the half side."""
    need_m = MIN_PERIODS_IN_HALF_SIDE * period_m
    if need_m <= half_side_m:
        return []
    return [
        f'{what} span {period_m:.2f} m, and a walk from the edge to the centre must cross '
        f'{MIN_PERIODS_IN_HALF_SIDE} ({need_m:.2f} m) but the half side is {half_side_m:.2f} m'
    ]


def _fit_pixels(lengths_m: Mapping[str, float], resolution_m: float) -> list[str]:
    """A problem for every length shorter than one pixel of the terrain."""
    return [
        f'{key}={value:g} m is below the {resolution_m:g} m pixel'
        for key, value in lengths_m.items()
        if value < resolution_m * (1.0 - 1e-9)
    ]
