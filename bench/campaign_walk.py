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


def walk_campaign(
    gait: GaitConfig,
    physics: PhysicsConfig,
    sim_seconds: float,
    seed: int,
    engine_params: dict | None = None,
) -> dict:
    """Walk campaign-like runs for `sim_seconds`; return slips, deviations and CPU seconds.

    `engine_params` go to pybullet.setPhysicsEngineParameter after the world is built (they
    stay with the client across the robot reloads of reset_robot)."""
    terrain = generate_terrain(TerrainConfig(), seed=TERRAIN_SEED)
    x_min, x_max, y_min, y_max = terrain.extent_m
    monitor = DeviationMonitor(DeviationThresholds(), 0.5 * (x_max - x_min), 0.5 * (y_max - y_min))
    placer = RimPlacer(seed)
    slips, reasons = {name: [] for name in LABELS}, collections.Counter()
    recorder = None
    with SimWorld(terrain, physics, gait_config=gait) as world:
        if engine_params:
            pybullet.setPhysicsEngineParameter(**engine_params, physicsClientId=world.client)
        period_steps = max(1, round(STATE_PERIOD_S / physics.timestep_s))
        steps_total = int(sim_seconds / physics.timestep_s)
        # A foot ball nearer the window edge than its radius may miss the ground: counted, so
        # a smaller window or margin shows whether it stays valid.
        covers, radius_m, window_escapes = world.ground.covers, world.robot.foot_radius_m, 0
        cpu0 = time.process_time()
        new_run = True
        for _ in range(steps_total // period_steps):
            if new_run:
                p = placer.next()
                world.reset_robot(p.x_m, p.y_m, p.yaw_rad)
                world.set_command(COMMAND_MPS)
                monitor.begin_run()
                recorder = RunRecorder(terrain.terrain_id, 'bench')
                new_run = False
            world.step(period_steps)
            state = world.state()
            status_ok = world.health()[0]
            window_escapes += not all(covers(*f.foot_position_m[:2], radius_m) for f in state.feet)
            view = to_view(state, 0)
            recorder.add_sample(
                view.stamp_s,
                view.position,
                view.orientation,
                view.linear_velocity,
                view.angular_velocity,
                COMMAND_MPS,
                0.0,
                view.feet,
            )
            reason = monitor.update(
                StateSample(
                    stamp_s=state.time_s,
                    status_ok=status_ok,
                    x_m=state.base_position_m[0],
                    y_m=state.base_position_m[1],
                    orientation_xyzw=state.base_orientation_xyzw,
                    feet_in_contact=tuple(f.in_contact for f in state.feet),
                    feet_xy_m=tuple(f.contact_position_m[:2] for f in state.feet),
                )
            )
            if reason is not None:
                reasons[str(reason)] += 1
                new_run = True
                for name, values in run_slips(recorder, terrain).items():
                    slips[name] += values
        if not new_run:  # the run still walking at the end
            for name, values in run_slips(recorder, terrain).items():
                slips[name] += values
        cpu_s = time.process_time() - cpu0
        timeouts, speed_mps = world.gait.touchdown_timeouts, world.gait.speed_mps
        window_moves = world.ground.moves
    return {
        'sim_s': sim_seconds,
        'cpu_s': cpu_s,
        'slips': slips,
        'reasons': dict(reasons),
        'timeouts': timeouts,
        'speed_mps': speed_mps,
        'window_moves': window_moves,
        'window_escapes': window_escapes,
    }
