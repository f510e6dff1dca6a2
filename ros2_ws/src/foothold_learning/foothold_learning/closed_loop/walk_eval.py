"""Closed-loop trials of `foothold walk-eval`: one crawl per arm, paired per trial.

A trial is a `TrialSpec` (terrain, start pose, heading, seed) and is run once per arm with
exactly the same spec: `nominal` (the gait's own footholds) or a scorer (`heuristic`, `svr`,
`cnn`) choosing them through `foothold_sim.foothold_selection`. The loop runs in-process on
`SimWorld` (the simulator node's physics and gait, without ROS): the scorer is called inside
the physics step exactly as the node's blocking `ScorerWait` is, so simulated time stops while
it thinks, and the measured latency is the scorer's own (no DDS round trip).

Each run ends as the robot supervisor would end it (its `DeviationMonitor`: roll/pitch over
40 deg, more than two feet in the air, terrain edge, no movement), on crossing (reaching the
start rim on the far side), or at a sim-time limit. Footholds and their slip are the
dataset's: the run is recorded with the recorder's `RunRecorder` and labelled with the
dataset builder's `run_rows` (the ball-centre slip `foot_slip_m`, the default training label).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from foothold_learning.errors import TerrainInputError

RIM_DIAMETER_M = 3.0  # start circle on the benchmark's small terrains (collection: 9.9 m)
START_JITTER_RAD = math.radians(20.0)  # start on the low (-x) side, facing the centre
WALK_SPEED_MPS = 0.15  # what the robot supervisor commands (the gait clips it)
# Stand this long after placement before walking (the supervisor's settle time): a crawl
# that starts before its feet have landed falls over on slopes of 5 deg and more.
STAND_BEFORE_WALK_S = 2.0
STATE_PERIOD_S = 0.01  # 100 Hz samples, as the simulator node publishes
TIME_LIMIT_FACTOR = 2.5  # sim-time limit = factor * rim diameter / the gait's top speed
FALL_REASONS = ('roll_pitch', 'feet_in_air')  # a fall is one of these
LABEL_COLUMN = 'foot_slip_m'  # training label (ball-centre slip, foothold_learning.dataset.reader)
CROSSED = 'crossed'
TIME_LIMIT = 'time_limit'


@dataclass(frozen=True)
class TrialSpec:
    """One paired trial: every arm walks exactly this."""

    terrain_file: str
    terrain_id: str
    # Terrain.difficulty_label: 'slope 10 deg, step 0.06 m' (thesis) or 'stones L3 gap 6 cm'
    level: str
    run_index: int
    seed: int
    x_m: float
    y_m: float
    yaw_rad: float


@dataclass
class TrialResult:
    """What one arm did on one trial."""

    spec: TrialSpec
    arm: str
    stop_reason: str
    sim_time_s: float
    wall_time_s: float
    distance_m: float
    footholds: int
    heavy_slips: int
    slips_m: list[float]
    latencies_s: list[float] = field(default_factory=list)
    chosen_xy: list[list[float]] = field(default_factory=list)
    nominal_xy: list[list[float]] = field(default_factory=list)
    touchdowns_xy: list[list[float]] = field(default_factory=list)
    failure_cause: str = ''  # walk_eval_feet.failure_cause ('' when it crossed)
    feet: dict = field(default_factory=dict)  # walk_eval_feet.stance_summary
    # swings that kept the nominal foothold because the scorer failed, refused or found
    # nothing valid (Selection.fallback)
    fallbacks: int = 0
    # Footholds per outcome cause (contract.FAILURE_CAUSES; 'gait': the crawl's own fall).
    failure_causes: dict[str, int] = field(default_factory=dict)

    @property
    def fell(self) -> bool:
        """A fall: roll/pitch or feet-in-air ended the run."""
        return self.stop_reason in FALL_REASONS

    @property
    def crossed(self) -> bool:
        """Reached the rim on the far side."""
        return self.stop_reason == CROSSED

    def to_json(self) -> dict:
        """Plain dict for the results file."""
        out = asdict(self)
        out['fell'], out['crossed'] = self.fell, self.crossed
        return out


def terrain_files(folders: Sequence[str]) -> list[Path]:
    """The <id>.json terrains of folders (terrain_set.json is not one)."""
    files = [
        p
        for folder in folders
        for p in sorted(Path(folder).glob('*.json'))
        if p.name != 'terrain_set.json'
    ]
    if not files:
        raise TerrainInputError(
            f'no terrains (<id>.json + .png) in {", ".join(folders)}; make some with '
            '`foothold terrain generate`'
        )
    return files


def trial_seed(set_seed: int, terrain_index: int, run_index: int) -> int:
    """Seed of trial (terrain, run), independent of the arm (the pairing)."""
    child = np.random.SeedSequence([set_seed, terrain_index, run_index])
    return int(child.generate_state(1, dtype=np.uint32)[0])


def _check_start_fits(terrain, path: Path, x_m: float, y_m: float) -> None:
    """TerrainInputError before any trial if a start pose is too near the terrain's edge."""
    from foothold_sim.world import PLACEMENT_EDGE_MARGIN_M

    if not terrain.contains(x_m, y_m, PLACEMENT_EDGE_MARGIN_M):
        raise TerrainInputError(
            f'terrain {terrain.terrain_id} ({path}) is too small for the rim: a start at '
            f'({x_m:.2f}, {y_m:.2f}) m must be {PLACEMENT_EDGE_MARGIN_M} m inside its extent '
            f'{terrain.extent_m}; use larger terrains or a smaller --rim-diameter-m'
        )


def _supported_start(terrain, path: Path, x_m, y_m, yaw_rad, feet, foot_radius_m):
    """The drawn start, or the nearest one (same heading) whose four nominal footholds stand on
    support (foothold_sim.support); TerrainInputError when none is near."""
    from foothold_sim.support import START_SEARCH_M, nearest_supported_start, start_supported

    if start_supported(terrain, feet, x_m, y_m, yaw_rad, foot_radius_m).all():
        return x_m, y_m
    found = nearest_supported_start(terrain, feet, x_m, y_m, yaw_rad, foot_radius_m)
    if found is None:
        raise TerrainInputError(
            f'terrain {terrain.terrain_id} ({path}) has no start within {START_SEARCH_M} m of '
            f'({x_m:.2f}, {y_m:.2f}) m whose four footholds stand on support; use a terrain '
            'with room for the robot to stand on the rim'
        )
    return found


def make_specs(
    terrain_files: list[Path],
    runs_per_terrain: int,
    set_seed: int,
    rim_diameter_m: float = RIM_DIAMETER_M,
    first_run: int = 0,
) -> list[TrialSpec]:
    """Paired trial specs: start on the rim's low (-x) side facing the centre, uphill. Runs
    first_run .. first_run + runs_per_terrain - 1 of each terrain: a later batch of a growing
    sample adds new trials and repeats none. A start whose four footholds are not on support
    moves to the nearest one that is (foothold_sim.support)."""
    from foothold_sim.gait import CrawlGait
    from foothold_sim.terrain import load_terrain

    gait = CrawlGait()
    feet, foot_radius = gait.nominal_feet_m, gait.robot.foot_radius_m
    specs = []
    for t_index, path in enumerate(terrain_files):
        terrain = load_terrain(path)
        for run in range(first_run, first_run + runs_per_terrain):
            seed = trial_seed(set_seed, t_index, run)
            rng = np.random.default_rng(seed)
            angle = math.pi + float(rng.uniform(-START_JITTER_RAD, START_JITTER_RAD))
            radius = 0.5 * rim_diameter_m
            x_m, y_m = radius * math.cos(angle), radius * math.sin(angle)
            _check_start_fits(terrain, path, x_m, y_m)
            yaw = math.atan2(-math.sin(angle), -math.cos(angle))
            x_m, y_m = _supported_start(terrain, path, x_m, y_m, yaw, feet, foot_radius)
            specs.append(
                TrialSpec(
                    terrain_file=str(path),
                    terrain_id=terrain.terrain_id,
                    level=terrain.difficulty_label,
                    run_index=run,
                    seed=seed,
                    x_m=x_m,
                    y_m=y_m,
                    yaw_rad=yaw,
                )
            )
    return specs


class _Foot:
    """The recorder's view of a simulator FootState (attribute names of the decoded msg)."""

    __slots__ = (
        'foot_id',
        'in_contact',
        'contact_position',
        'foot_position',
        'foot_orientation',
        'contact_force',
        'contact_torque',
    )

    def __init__(self, foot) -> None:
        self.foot_id = foot.foot_id
        self.in_contact = foot.in_contact
        self.contact_position = foot.contact_position_m
        self.foot_position = foot.foot_position_m
        self.foot_orientation = foot.foot_orientation_xyzw
        self.contact_force = foot.contact_force_n
        self.contact_torque = foot.contact_torque_nm


def _monitor(terrain):
    from foothold_supervisor.deviation import DeviationMonitor, DeviationThresholds

    x_min, x_max, y_min, y_max = terrain.extent_m
    return DeviationMonitor(DeviationThresholds(), 0.5 * (x_max - x_min), 0.5 * (y_max - y_min))


def _explorer(spec: TrialSpec, selector, radius_m: float):
    """Exploration around `selector`'s choice (None: the nominal foothold), seeded by the
    trial's seed and start pose as the simulator seeds a run."""
    from foothold_sim.exploration import ExploreAround, Explorer, run_seed

    seed = run_seed(spec.seed, spec.x_m, spec.y_m, spec.yaw_rad)
    return ExploreAround(selector, Explorer(radius_m, seed=seed))


def run_trial(
    spec: TrialSpec,
    arm: str,
    scorer=None,
    rim_diameter_m: float = RIM_DIAMETER_M,
    record_dir: Path | None = None,
    gait_config=None,
    selection_config=None,
    explore_radius_m: float = 0.0,
) -> TrialResult:
    """Walk one trial with one arm; `scorer` None = nominal footholds; `gait_config` None =
    the crawl's defaults (a `foothold_sim.gait.GaitConfig` otherwise, the same for every arm);
    `selection_config` None = the selector's defaults (`SelectionConfig`). With
    `explore_radius_m` > 0 each swing goes to a random candidate within that radius of the
    arm's own choice (collection data around where the arm steps, seeded by the trial)."""
    from foothold_learning import contract
    from foothold_learning.closed_loop.walk_eval_feet import (
        GaitStanceLog,
        failure_cause,
        stance_summary,
    )
    from foothold_learning.dataset.build_config import DatasetConfig
    from foothold_learning.dataset.features import run_rows
    from foothold_recorder.recording import RunRecorder, write_recording
    from foothold_recorder.terrain_binding import terrain_binding
    from foothold_sim.foothold_selection import FootholdSelector
    from foothold_sim.gait import Phase
    from foothold_sim.robot_description import FOOT_IDS
    from foothold_sim.state import HealthStatus
    from foothold_sim.terrain import load_terrain
    from foothold_sim.world import SimWorld
    from foothold_supervisor.deviation import StateSample

    terrain = load_terrain(spec.terrain_file)
    config = DatasetConfig()
    run_id = f'{spec.terrain_id}_run{spec.run_index:03d}_{arm}'
    binding = terrain_binding(Path(spec.terrain_file).parent, spec.terrain_id)
    recorder = RunRecorder(spec.terrain_id, run_id, terrain=binding)
    monitor = _monitor(terrain)
    started = time.perf_counter()
    with SimWorld(terrain, seed=spec.seed, gait_config=gait_config) as world:
        selector = None
        if scorer is not None:
            selector = (
                FootholdSelector(scorer)
                if selection_config is None
                else FootholdSelector(scorer, selection_config)
            )
            world.gait.foothold_selector = selector
        if explore_radius_m > 0.0:
            world.gait.foothold_selector = _explorer(spec, selector, explore_radius_m)
        world.reset_robot(spec.x_m, spec.y_m, spec.yaw_rad)
        tracker = GaitStanceLog(terrain, world.robot.foot_radius_m)
        gait = world.gait
        walk_from_s = world.time_s + STAND_BEFORE_WALK_S
        steps = max(1, round(STATE_PERIOD_S / world.config.timestep_s))
        c = world.gait.config
        top_speed = min(c.max_speed_mps, c.max_stride_m / c.cycle_duration_s)
        limit_s = TIME_LIMIT_FACTOR * rim_diameter_m / top_speed
        start_xy = np.array([spec.x_m, spec.y_m])
        reason = TIME_LIMIT
        limit_s += walk_from_s
        while world.time_s < limit_s:
            if world.time_s >= walk_from_s:
                world.set_command(WALK_SPEED_MPS, 0.0)
            world.step(steps)
            state, status, _ = world.state_and_health()
            if status is not HealthStatus.OK:
                reason = 'sim_unhealthy'
                break
            recorder.add_sample(
                state.time_s,
                state.base_position_m,
                state.base_orientation_xyzw,
                state.base_linear_velocity_mps,
                state.base_angular_velocity_radps,
                WALK_SPEED_MPS,
                0.0,
                [_Foot(f) for f in state.feet],
            )
            feet = [list(f.foot_position_m) for f in state.feet]
            swing = gait.swing_leg
            tracker.update(
                state.time_s,
                None if swing is None else FOOT_IDS.index(swing),
                gait.phase is Phase.SHIFT,
                feet,
                [list(f.contact_position_m) if f.in_contact else None for f in state.feet],
            )
            stop = monitor.update(StateSample.of_sim_state(state))
            if stop is not None:
                reason = str(stop)
                break
            xy = np.array(state.base_position_m[:2])
            if np.hypot(*xy) >= 0.5 * rim_diameter_m and float(xy @ start_xy) < 0.0:
                reason = CROSSED
                break
        final = world.state()
        end_xy = np.array(final.base_position_m[:2])
        tracker.finish(final.time_s, [list(f.foot_position_m) for f in final.feet])
        end_s = final.time_s
        sim_time_s = max(world.time_s - walk_from_s, 0.0)  # walking time: speed
    recording = recorder.finish(reason)
    if record_dir is not None:
        record_dir.mkdir(parents=True, exist_ok=True)
        write_recording(record_dir / f'{run_id}.json', recording)
    columns, _ = run_rows(recording, terrain, config, run_id)
    slips = columns[LABEL_COLUMN][np.isfinite(columns[LABEL_COLUMN])]
    history = selector.history if selector is not None else []
    return TrialResult(
        spec=spec,
        arm=arm,
        stop_reason=reason,
        sim_time_s=sim_time_s,
        wall_time_s=time.perf_counter() - started,
        distance_m=float(np.hypot(*(end_xy - start_xy))),
        footholds=int(slips.size),
        heavy_slips=int(np.count_nonzero(contract.is_heavy_slip(slips))),
        slips_m=slips.tolist(),
        latencies_s=[h.latency_s for h in history],
        chosen_xy=[h.chosen_xy.tolist() for h in history],
        nominal_xy=[h.nominal_xy.tolist() for h in history],
        touchdowns_xy=columns['foot_touchdown_position_m'][:, :2].tolist(),
        failure_cause=failure_cause(reason, reason == CROSSED, tracker, end_s),
        feet=stance_summary(tracker.stances),
        fallbacks=sum(1 for h in history if h.fallback),
        failure_causes={
            contract.FAILURE_CAUSES[code]: int(n)
            for code, n in zip(*np.unique(columns['failure_cause'], return_counts=True))
        },
    )
