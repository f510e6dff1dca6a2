"""One foothold per stance on real PyBullet contacts: as many footholds as the gait's swings.

A crawl over a checkerboard of 5 cm squares, 3 cm high: feet stand on edges, where their
contact flickers. Every state is recorded twice: with the stance rule (the recorder's) and cut
at every contact change (recording formats 1 and 2). Each foot has one stance before its first
swing and one after each swing it finished; the cut recording has many more footholds, and
joining its segments by the rule gives the recorder's footholds.
"""

from __future__ import annotations

import collections

import numpy as np

from foothold_recorder.recording import RunRecorder
from foothold_recorder.run_session import add_state
from foothold_recorder.stance_merge import one_foothold_per_stance
from foothold_sim.exploration import TargetLog
from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.state_message import to_view
from foothold_sim.terrain import Terrain
from foothold_sim.world import PhysicsConfig, SimWorld

WALK_S = 12.0
PERIOD_STEPS = 4  # 100 Hz states at 2.5 ms steps
CELL_PX, CELL_HEIGHT_M = 5, 0.03  # 5 cm squares at 1 cm per pixel


def checkerboard(size_px: int = 257) -> Terrain:
    """Squares alternately 0 and CELL_HEIGHT_M high: edges everywhere."""
    index = np.arange(size_px) // CELL_PX
    heights = ((index[:, None] + index[None, :]) % 2) * CELL_HEIGHT_M
    return Terrain('checkerboard', heights.astype(np.float32), 0.01)


def test_footholds_are_the_gaits_stances_where_contact_flickers_at_edges() -> None:
    terrain = checkerboard()
    log = TargetLog()
    stance, cut = RunRecorder('t', 'r'), RunRecorder('t', 'r', stance_min_air_s=0.0)
    with SimWorld(terrain, PhysicsConfig(window_size_px=129)) as world:
        world.gait.foothold_selector = log
        world.reset_robot(-0.3, 0.0, 0.0)
        world.set_command(0.15)
        for _ in range(int(WALK_S / world.config.timestep_s) // PERIOD_STEPS):
            world.step(PERIOD_STEPS)
            view = to_view(world.state(), 0)
            for recorder in (stance, cut):
                add_state(recorder, view, (0.15, 0.0))
        in_swing = world.gait.swing_leg
    swings = collections.Counter(t.foot_id for t in log.drain())
    recording, segments = stance.finish('done'), cut.finish('done')
    footholds = collections.Counter(f.foot_id for f in recording.footholds)
    assert sum(swings.values()) >= 8
    for foot in FOOT_IDS:
        finished = swings[foot] - (foot == in_swing)
        assert footholds[foot] == finished + 1, (foot, footholds, swings)
    assert len(segments.footholds) >= len(recording.footholds) + 5  # the edges flicker
    joined = one_foothold_per_stance(segments)
    assert [f.timestamps[0] for f in joined.footholds] == [
        f.timestamps[0] for f in recording.footholds
    ]
