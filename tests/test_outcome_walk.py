"""The outcome label on real PyBullet walks: trenches 12 cm deep across the path, and flat ground.

Checked against the terrain's own geometry, not the contract's rule: a ball whose stance ends
deep in a trench (centre below the rim by more than two ball radii) is a `gap` failure; a run
that fell has its stance feet labelled with a fall cause; flat ground gives no failure.
"""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning import contract
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_recorder.recording import RunRecorder
from foothold_recorder.run_session import add_state
from foothold_sim.state_message import to_view
from foothold_sim.terrain import Terrain
from foothold_sim.world import PhysicsConfig, SimWorld
from foothold_supervisor.deviation import DeviationMonitor, DeviationThresholds, StateSample

SIZE_PX = 401
DEPTH_M = 0.12
TRENCH_PERIOD_M, TRENCH_WIDTH_M = 0.30, 0.06
WALK_S = 30.0


def trenches() -> Terrain:
    """Flat at 0 behind the start; ahead, a 6 cm trench every 30 cm, 12 cm deep."""
    x = (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * 0.01
    heights = np.zeros((SIZE_PX, SIZE_PX), np.float32)
    heights[:, ((x % TRENCH_PERIOD_M) < TRENCH_WIDTH_M) & (x > -0.1)] = -DEPTH_M
    return Terrain('trenches', heights, 0.01)


def walk(terrain: Terrain) -> tuple[dict, str]:
    """Walk until the supervisor's rules stop the run (or WALK_S); its dataset rows."""
    recorder = RunRecorder(terrain.terrain_id, 'r')
    monitor = DeviationMonitor(DeviationThresholds(), 2.0, 2.0)
    reason = 'time_limit'
    with SimWorld(terrain, PhysicsConfig(window_size_px=129)) as world:
        world.reset_robot(-0.6, 0.0, 0.0)
        world.set_command(0.15)
        monitor.begin_run()
        for _ in range(int(WALK_S / world.config.timestep_s) // 4):
            world.step(4)
            state = world.state()
            add_state(recorder, to_view(state, 0), (0.15, 0.0))
            stop = monitor.update(StateSample.of_sim_state(state, world.health()[0]))
            if stop is not None:
                reason = str(stop)
                break
    columns, _ = run_rows(recorder.finish(reason), terrain, DatasetConfig(), 'r')
    return columns, reason


@pytest.mark.slow
def test_footholds_in_trenches_and_falls_are_labelled_by_their_cause() -> None:
    columns, reason = walk(trenches())
    causes = [contract.FAILURE_CAUSES[c] for c in columns['failure_cause']]
    deep = columns['foot_liftoff_position_m'][:, 2] < -2 * contract.FOOT_RADIUS_M
    assert all(cause == 'gap' for cause, d in zip(causes, deep) if d)
    np.testing.assert_array_equal(
        columns['failure'], [c in contract.FOOTHOLD_FAILURE_CAUSES for c in causes]
    )
    if reason in contract.FALL_STOP_REASONS:
        assert {'fall', 'gait'} & set(causes)
    assert deep.any() or reason in contract.FALL_STOP_REASONS  # the trenches mattered


def test_flat_ground_gives_no_failure() -> None:
    columns, reason = walk(Terrain.flat(SIZE_PX))
    assert reason == 'time_limit'
    assert len(columns['failure']) >= 20 and not columns['failure'].any()
    assert not columns['failure_cause'].any()
