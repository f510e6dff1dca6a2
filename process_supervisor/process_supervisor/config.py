"""Knobs of the process supervisor: frozen dataclasses with units in their names."""

from __future__ import annotations

import math
import re
import signal
from dataclasses import asdict, dataclass, field
from enum import Enum, StrEnum
from pathlib import Path
from typing import Any

from process_supervisor.errors import ConfigError

# Defaults. A full 2049 x 2049 heightfield takes about 20 s to build (PLATFORM_NOTES), so the
# simulation can take a while to run (sim_time_s > 0): the grace period leaves three times that.
DEFAULT_START_GRACE_PERIOD_S = 60.0
DEFAULT_HANG_TIMEOUT_S = 60.0
# No new foothold for this long while the simulation advances is a bad state too (the robot
# supervisor resets a robot that has not moved for 15 s, thesis section 3.1.4).
DEFAULT_FOOTHOLD_STALL_TIMEOUT_S = 600.0
DEFAULT_STUCK_PROCESS_TIMEOUT_S = 10.0
# Restart the graph every 30 min so leaks and slow instabilities never build up (thesis 3.1.3).
DEFAULT_MAX_GRAPH_LIFETIME_S = 30 * 60.0
# A graph RUNNING this long is healthy: a later failure is not a start problem.
DEFAULT_HEALTHY_UPTIME_S = 30.0
DEFAULT_MAX_FAST_FAILURES = 5
DEFAULT_BACKOFF_INITIAL_S = 1.0
DEFAULT_BACKOFF_FACTOR = 2.0
DEFAULT_BACKOFF_MAX_S = 60.0
# SIGINT lets the recorder finish the run in progress (MCAP summary written in finish()).
DEFAULT_SIGINT_TIMEOUT_S = 15.0
DEFAULT_SIGTERM_TIMEOUT_S = 5.0
DEFAULT_SIGKILL_TIMEOUT_S = 5.0
DEFAULT_TICK_INTERVAL_S = 0.5
DEFAULT_DOMAIN_ID_BASE = 40
# Fast DDS computes its ports from the domain id; ids above 232 overflow the port range.
MAX_DOMAIN_ID = 232
DEFAULT_SHM_DIR = Path('/dev/shm')
DEFAULT_SHM_MIN_AGE_S = 2.0
DEFAULT_SHM_CLEANUP_INTERVAL_S = 300.0
# Numbered runs one graph is given at a time (all on one terrain); ours: a few minutes of work
# at ~10 s of wall time per run, so a lost graph costs little and workers end close together.
DEFAULT_RUNS_PER_GRAPH = 20

_DURATION_UNITS_S = {'s': 1.0, 'm': 60.0, 'h': 3600.0, 'd': 86400.0}
_DURATION_PART = re.compile(r'(\d+(?:\.\d*)?|\.\d+)([smhd])')


class RestartPolicy(StrEnum):
    """When a graph whose process exited is started again (supervisord's autorestart)."""

    ALWAYS = 'always'  # after any exit, whatever the exit code
    ON_FAILURE = 'on-failure'  # only if the exit code is not in expected_exit_codes
    NEVER = 'never'  # never after an exit or a hang (planned lifetime restarts still happen)


class TerrainOrder(StrEnum):
    """How the terrain of each graph start is picked."""

    ROUND_ROBIN = 'round-robin'
    RANDOM = 'random'


def parse_duration(text: str) -> float:
    """Parse '90s', '30m', '8h', '1h30m' or plain seconds ('45') into seconds."""
    value = text.strip().lower()
    try:
        seconds = float(value)
    except ValueError:
        parts = _DURATION_PART.findall(value)
        if not parts or ''.join(a + u for a, u in parts) != value:
            message = f'invalid duration {text!r}: use a number with a unit, e.g. 90s, 30m, 8h'
            raise ConfigError(message) from None
        seconds = sum(float(amount) * _DURATION_UNITS_S[unit] for amount, unit in parts)
    if not math.isfinite(seconds) or seconds < 0:
        raise ConfigError(f'invalid duration {text!r}: it must be a positive time, e.g. 30m')
    return seconds


def format_duration(seconds: float) -> str:
    """Format seconds for people: '45.0 s', '12 min 3 s', '8 h 0 min'."""
    if seconds < 60:
        return f'{seconds:.1f} s'
    minutes, secs = divmod(round(seconds), 60)
    if minutes < 60:
        return f'{minutes} min {secs} s'
    hours, minutes = divmod(minutes, 60)
    return f'{hours} h {minutes} min'


def _require(condition: bool, message: str) -> None:
    """Raise ConfigError(message) unless condition holds."""
    if not condition:
        raise ConfigError(message)


@dataclass(frozen=True)
class BackoffPolicy:
    """Delay before restarting after the k-th fast consecutive failure: initial * factor**(k-1)."""

    initial_s: float = DEFAULT_BACKOFF_INITIAL_S
    factor: float = DEFAULT_BACKOFF_FACTOR
    max_s: float = DEFAULT_BACKOFF_MAX_S

    def __post_init__(self) -> None:
        """Refuse delays that make no sense."""
        _require(self.initial_s >= 0, f'backoff initial_s must be >= 0, got {self.initial_s}')
        _require(self.factor >= 1, f'backoff factor must be >= 1, got {self.factor}')
        _require(self.max_s >= self.initial_s, 'backoff max_s must be >= initial_s')

    def delay_s(self, consecutive_failures: int) -> float:
        """Delay after that many fast consecutive failures (0 or 1 -> the initial delay)."""
        exponent = max(consecutive_failures - 1, 0)
        return min(self.initial_s * self.factor**exponent, self.max_s)


@dataclass(frozen=True)
class StopEscalation:
    """How long each stop signal gets before the next one goes to the whole process group."""

    sigint_timeout_s: float = DEFAULT_SIGINT_TIMEOUT_S
    sigterm_timeout_s: float = DEFAULT_SIGTERM_TIMEOUT_S
    sigkill_timeout_s: float = DEFAULT_SIGKILL_TIMEOUT_S

    def __post_init__(self) -> None:
        """Refuse negative timeouts."""
        for name, value in asdict(self).items():
            _require(value >= 0, f'stop escalation {name} must be >= 0, got {value}')

    def phases(self) -> tuple[tuple[signal.Signals, float], ...]:
        """The (signal, seconds to wait after it) sequence, in order."""
        return (
            (signal.SIGINT, self.sigint_timeout_s),
            (signal.SIGTERM, self.sigterm_timeout_s),
            (signal.SIGKILL, self.sigkill_timeout_s),
        )


@dataclass(frozen=True)
class WorkerConfig:
    """Knobs of one worker's state machine (see docs/process_supervisor.md)."""

    # STARTING: a fresh status file with sim_time_s > 0 must appear within this of the spawn.
    start_grace_period_s: float = DEFAULT_START_GRACE_PERIOD_S
    # RUNNING: sim_time_s must advance at least once within this time.
    hang_timeout_s: float = DEFAULT_HANG_TIMEOUT_S
    # RUNNING: a new foothold (status count or finished recording) within this time; None: off.
    foothold_stall_timeout_s: float | None = DEFAULT_FOOTHOLD_STALL_TIMEOUT_S
    # A graph process in state stopped (T) for this long makes the graph hung.
    stuck_process_timeout_s: float = DEFAULT_STUCK_PROCESS_TIMEOUT_S
    # Planned restart after this much uptime; None: never.
    max_graph_lifetime_s: float | None = DEFAULT_MAX_GRAPH_LIFETIME_S
    # A failure before RUNNING or within this time of it is fast; longer in RUNNING resets.
    healthy_uptime_s: float = DEFAULT_HEALTHY_UPTIME_S
    # This many fast consecutive failures -> FAILED.
    max_fast_failures: int = DEFAULT_MAX_FAST_FAILURES
    restart_policy: RestartPolicy = RestartPolicy.ALWAYS
    expected_exit_codes: frozenset[int] = frozenset({0})
    backoff: BackoffPolicy = field(default_factory=BackoffPolicy)
    stop: StopEscalation = field(default_factory=StopEscalation)

    def __post_init__(self) -> None:
        """Refuse values the state machine cannot work with."""
        for name in ('start_grace_period_s', 'hang_timeout_s', 'stuck_process_timeout_s'):
            value = getattr(self, name)
            _require(value > 0, f'{name} must be > 0 s, got {value}')
        for name in ('foothold_stall_timeout_s', 'max_graph_lifetime_s'):
            value = getattr(self, name)
            _require(value is None or value > 0, f'{name} must be > 0 s or None, got {value}')
        _require(self.healthy_uptime_s >= 0, 'healthy_uptime_s must be >= 0')
        _require(self.max_fast_failures >= 1, 'max_fast_failures must be >= 1')
        _require(isinstance(self.restart_policy, RestartPolicy), 'restart_policy: RestartPolicy')


@dataclass(frozen=True)
class SupervisorConfig:
    """Knobs of a whole campaign: N workers, terrain choice, timing, /dev/shm hygiene."""

    workers: int = 1
    # Worker i runs with ROS_DOMAIN_ID = domain_id_base + i, isolating the graphs.
    domain_id_base: int = DEFAULT_DOMAIN_ID_BASE
    # Campaign length; None: until Ctrl-C / SIGTERM (or until the numbered runs are done).
    duration_s: float | None = None
    # Numbered runs 0..runs-1 (terrain and placements from seed and index); None: endless.
    runs: int | None = None
    runs_per_graph: int = DEFAULT_RUNS_PER_GRAPH
    # Graphs in lockstep (the simulator never runs ahead of the robot supervisor's decisions);
    # False: the simulator runs free, as before, and runs depend on CPU timing.
    lockstep: bool = True
    # Each swing goes to a seeded random candidate of the foothold selector's grid within this
    # radius of the nominal foothold (simulator parameter explore_radius_m); 0: nominal.
    explore_radius_m: float = 0.0
    tick_interval_s: float = DEFAULT_TICK_INTERVAL_S
    terrain_order: TerrainOrder = TerrainOrder.ROUND_ROBIN
    seed: int = 0
    shm_dir: Path = DEFAULT_SHM_DIR
    # A shared-memory file younger than this is never removed (it may be being created).
    shm_min_age_s: float = DEFAULT_SHM_MIN_AGE_S
    shm_cleanup_interval_s: float = DEFAULT_SHM_CLEANUP_INTERVAL_S
    worker: WorkerConfig = field(default_factory=WorkerConfig)

    def __post_init__(self) -> None:
        """Refuse values that cannot work, saying what to pass instead."""
        _require(self.workers >= 1, f'--workers must be >= 1, got {self.workers}')
        last_domain = self.domain_id_base + self.workers - 1
        _require(
            self.domain_id_base >= 0 and last_domain <= MAX_DOMAIN_ID,
            f'ROS_DOMAIN_IDs {self.domain_id_base}..{last_domain} are out of 0..{MAX_DOMAIN_ID}:'
            ' lower --domain-id-base or --workers',
        )
        _require(self.duration_s is None or self.duration_s > 0, '--duration must be > 0')
        _require(self.runs is None or self.runs >= 1, f'--runs must be >= 1, got {self.runs}')
        _require(
            self.lockstep or self.runs is None,
            '--runs needs lockstep graphs (they make a run independent of CPU speed):'
            ' drop --free-running',
        )
        _require(
            self.runs_per_graph >= 1, f'--runs-per-graph must be >= 1, got {self.runs_per_graph}'
        )
        problem = _explore_radius_problem(self.explore_radius_m)
        _require(problem is None, f'--explore-radius-m: {problem}')
        _require(self.tick_interval_s > 0, 'tick_interval_s must be > 0')
        _require(self.shm_min_age_s >= 0, 'shm_min_age_s must be >= 0')
        _require(self.shm_cleanup_interval_s > 0, 'shm_cleanup_interval_s must be > 0')

    def to_json(self) -> dict[str, Any]:
        """The resolved config as JSON-ready values (saved with every session)."""
        return _jsonable(asdict(self))


def _explore_radius_problem(radius_m: float) -> str | None:
    """The simulator's own check of explore_radius_m (foothold_sim.exploration)."""
    from foothold_sim.exploration import explore_radius_problem

    return explore_radius_problem(radius_m)


def _jsonable(value: Any) -> Any:
    """Turn dataclass dicts with enums, paths and sets into plain JSON values."""
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(item) for item in value]
    if isinstance(value, (set, frozenset)):
        return sorted(_jsonable(item) for item in value)
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, Path):
        return str(value)
    return value
