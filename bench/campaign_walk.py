"""Campaign-like walks without ROS, labelled as the dataset builder labels them.

Shared by bench/gait_speed (gait timings) and bench/physics_levers (physics settings): rim
placements from one seed on the rough 2049 px benchmark terrain, the robot supervisor's
deviation rules (foothold_supervisor.deviation), a new placement after each deviation, and
both slip labels of every foothold (recorder segmentation, foothold_learning.contract rule,
all footholds unfiltered).
"""

from __future__ import annotations

import collections
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for package in (
    'foothold_sim',
    'foothold_supervisor',
    'foothold_recorder',
    'foothold_msgs',
    'foothold_learning',
):
    sys.path.insert(0, str(REPO / 'ros2_ws' / 'src' / package))

import numpy as np
import pybullet

from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_recorder.recording import RunRecorder
from foothold_sim.gait import GaitConfig
from foothold_sim.state_message import to_view
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.world import PhysicsConfig, SimWorld
from foothold_supervisor.deviation import (
    DeviationMonitor,
    DeviationThresholds,
    StateSample,
)
from foothold_supervisor.placement import RimPlacer

TERRAIN_SEED = 7  # the rough benchmark terrain of bench/sim_speed
COMMAND_MPS = 0.15  # the robot supervisor's walk command; the gait caps it by its stride
STATE_PERIOD_S = 0.01  # the node's 100 Hz state rate
LABELS = ('foot_slip_m', 'slip_m')  # ball centre, contact point


def run_slips(recorder: RunRecorder, terrain: object) -> dict[str, list[float]]:
    """Both labels of a finished run's footholds (finite ones), as the dataset has them."""
    columns, _ = run_rows(recorder.finish('bench'), terrain, DatasetConfig(), 'bench')
    return {name: [float(v) for v in columns[name] if np.isfinite(v)] for name in LABELS}


class CampaignWalk:
    """One world walking campaign-like runs, advanced in slices (so variants can interleave
    in one process and share the machine's load alike); CPU counted only inside advance()."""

    def __init__(
        self,
        gait: GaitConfig,
        physics: PhysicsConfig,
        seed: int,
        engine_params: dict | None = None,
    ) -> None:
        """Build the terrain and world; `engine_params` go to setPhysicsEngineParameter (they
        stay with the client across the robot reloads of reset_robot)."""
        self.terrain = generate_terrain(TerrainConfig(), seed=TERRAIN_SEED)
        x_min, x_max, y_min, y_max = self.terrain.extent_m
        self.monitor = DeviationMonitor(
            DeviationThresholds(), 0.5 * (x_max - x_min), 0.5 * (y_max - y_min)
        )
        self.placer = RimPlacer(seed)
        self.world = SimWorld(self.terrain, physics, gait_config=gait)
        if engine_params:
            pybullet.setPhysicsEngineParameter(**engine_params, physicsClientId=self.world.client)
        self.period_steps = max(1, round(STATE_PERIOD_S / physics.timestep_s))
        self.slips = {name: [] for name in LABELS}
        self.reasons = collections.Counter()
        self.recorder = None
        self.new_run = True
        self.sim_s = self.cpu_s = 0.0
        # A foot ball nearer the window edge than its radius may miss the ground: counted, so
        # a smaller window or margin shows whether it stays valid.
        self.window_escapes = 0

    def advance(self, sim_seconds: float) -> None:
        """Walk `sim_seconds` more (whole state periods)."""
        world, terrain, period = self.world, self.terrain, self.period_steps
        covers, radius_m = world.ground.covers, world.robot.foot_radius_m
        periods = int(round(sim_seconds / world.config.timestep_s)) // period
        cpu0 = time.process_time()
        for _ in range(periods):
            if self.new_run:
                p = self.placer.next()
                world.reset_robot(p.x_m, p.y_m, p.yaw_rad)
                world.set_command(COMMAND_MPS)
                self.monitor.begin_run()
                self.recorder = RunRecorder(terrain.terrain_id, 'bench')
                self.new_run = False
            world.step(period)
            state = world.state()
            status_ok = world.health()[0]
            self.window_escapes += not all(
                covers(*f.foot_position_m[:2], radius_m) for f in state.feet
            )
            view = to_view(state, 0)
            self.recorder.add_sample(
                view.stamp_s,
                view.position,
                view.orientation,
                view.linear_velocity,
                view.angular_velocity,
                COMMAND_MPS,
                0.0,
                view.feet,
            )
            reason = self.monitor.update(StateSample.of_sim_state(state, status_ok))
            if reason is not None:
                self.reasons[str(reason)] += 1
                self.new_run = True
                self._add_run_slips()
        self.cpu_s += time.process_time() - cpu0
        self.sim_s += periods * period * world.config.timestep_s

    def _add_run_slips(self) -> None:
        for name, values in run_slips(self.recorder, self.terrain).items():
            self.slips[name] += values

    def finish(self) -> dict:
        """Label the run still walking, close the world, return the tallies."""
        cpu0 = time.process_time()
        if not self.new_run:
            self._add_run_slips()
            self.new_run = True
        self.cpu_s += time.process_time() - cpu0
        world = self.world
        result = {
            'sim_s': self.sim_s,
            'cpu_s': self.cpu_s,
            'slips': self.slips,
            'reasons': dict(self.reasons),
            'timeouts': world.gait.touchdown_timeouts,
            'speed_mps': world.gait.speed_mps,
            'window_moves': world.ground.moves,
            'window_escapes': self.window_escapes,
        }
        world.close()
        return result


def walk_campaign(
    gait: GaitConfig,
    physics: PhysicsConfig,
    sim_seconds: float,
    seed: int,
    engine_params: dict | None = None,
) -> dict:
    """Walk campaign-like runs for `sim_seconds`; return slips, deviations and CPU seconds."""
    walk = CampaignWalk(gait, physics, seed, engine_params)
    walk.advance(sim_seconds)
    return walk.finish()
