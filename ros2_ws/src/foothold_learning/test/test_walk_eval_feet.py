"""Where the feet went and why a run failed (walk_eval_feet), and the oracle arm, on planted
stepping stones: a real FootholdSelector, real terrain geometry, and one real crawl."""

from __future__ import annotations

import numpy as np

from foothold_learning.closed_loop.foothold_scorers import ORACLE_UNSAFE_M, OracleScorer
from foothold_learning.closed_loop.walk_eval_feet import (
    HEAVY_SLIP_M,
    GaitStanceLog,
    failure_cause,
    stance_summary,
)
from foothold_learning.closed_loop.walk_eval_ladder import ladder_markdown, ladder_table
from foothold_sim.foothold_selection import FootholdSelector, SwingContext
from foothold_sim.support import supported
from foothold_sim.terrain import Terrain

RADIUS_M = 0.025
SIZE_PX = 301


def stones() -> Terrain:
    """20 cm stones (tops at 0) between 6 cm gaps 12 cm deep, gaps centred on x, y = 0.1 +
    0.26 k."""
    c = (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * 0.01
    x, y = np.meshgrid(c, c)
    heights = np.zeros((SIZE_PX, SIZE_PX), np.float32)
    for axis in (x, y):
        phase = np.mod(axis - 0.1 + 0.13, 0.26) - 0.13
        heights[np.abs(phase) < 0.03] = -0.12
    return Terrain('stones', heights, 0.01)


def _feed(tracker: GaitStanceLog, t: float, swing: int | None, feet, shifting=False):
    contacts = [None if leg == swing else list(f) for leg, f in enumerate(feet)]
    tracker.update(t, swing, shifting, [list(f) for f in feet], contacts)


def test_a_foot_that_lands_on_a_stone_and_slides_into_the_gap_is_counted_and_named():
    terrain = stones()
    feet = np.array([[-0.05, -0.05, RADIUS_M]] * 4)  # on the stone between the gaps
    tracker = GaitStanceLog(terrain, RADIUS_M)
    _feed(tracker, 0.0, None, feet)
    _feed(tracker, 1.0, 0, feet)  # leg 0 swings ...
    _feed(tracker, 2.0, None, feet)  # ... and lands on the stone
    for k in range(10):  # during the shift it slides 6 cm into the gap at x = 0.1 - 0.03
        slid = feet.copy()
        slid[0] = [-0.05 + 0.012 * (k + 1), -0.05, RADIUS_M - 0.012 * (k + 1)]
        _feed(tracker, 2.1 + 0.1 * k, None, slid, shifting=True)
    tracker.finish(3.5, slid.tolist())
    moved = [s for s in tracker.stances if s.leg == 0 and not s.first]
    assert len(moved) == 1 and moved[0].landed_supported and moved[0].ended_in_gap
    assert moved[0].contact_travel_m > HEAVY_SLIP_M
    assert moved[0].shift_path_m > 0.1
    summary = stance_summary(tracker.stances)
    assert summary['supported_to_gap'] == 1 and summary['start_unsupported'] == 0
    assert failure_cause('roll_pitch', False, tracker, 3.5) == 'foot_in_gap'
    assert failure_cause('crossed', True, tracker, 3.5) == ''


def test_a_fall_with_the_feet_in_place_is_the_gaits_own_failure():
    terrain = stones()
    feet = np.array([[-0.05, -0.05, RADIUS_M]] * 4)
    tracker = GaitStanceLog(terrain, RADIUS_M)
    for k in range(5):
        _feed(tracker, 0.5 * k, k % 4 if k % 2 else None, feet)
    tracker.finish(2.5, feet.tolist())
    assert failure_cause('roll_pitch', False, tracker, 2.5) == 'gait'
    assert failure_cause('no_movement', False, tracker, 2.5) == 'stalled'


def test_the_oracle_steers_a_swing_off_the_gap_to_the_nearest_supported_candidate():
    terrain = stones()
    scorer = OracleScorer(terrain)
    selector = FootholdSelector(scorer)
    nominal = np.array([0.08, -0.05])  # in the gap at x 0.07 to 0.13
    context = SwingContext(
        leg=0,
        nominal_xy=nominal,
        heading_rad=0.0,
        feet_xy=np.array([[0.05, 0.2], [0.05, -0.2], [-0.45, 0.2], [-0.45, -0.2]]),
        stance_point_xy=nominal - [0.05, 0.0],
        next_legs=(3, 1, 2),
    )
    chosen = selector(context)
    slip, valid = scorer('LF', 0.0, np.vstack((nominal, chosen)))
    assert valid.all() and slip.tolist() == [ORACLE_UNSAFE_M, 0.0]
    margin = RADIUS_M + scorer.edge_margin_m
    assert supported(terrain, chosen[None], margin)[0]
    # Nearest: no feasible candidate closer to nominal is supported.
    feasible = selector.feasible(context)
    closer = feasible[np.hypot(*(feasible - nominal).T) < np.hypot(*(chosen - nominal)) - 1e-9]
    assert not supported(terrain, closer, margin).any()


def test_the_ladder_table_counts_causes_and_crossings():
    class Result:
        def __init__(self, crossed, cause, level):
            self.crossed, self.failure_cause, self.arm = crossed, cause, 'nominal'
            self.level = level
            self.feet = {'contact_travel_m': [0.01], 'shift_path_m': [0.0]}

    results = [
        Result(True, '', 'a'),
        Result(False, 'foot_in_gap', 'a'),
        Result(False, 'gait', 'a'),
    ]
    table = ladder_table(results, lambda r: r.level)
    cell = table['a']['nominal']
    assert cell['crossed'] == 1 and cell['causes']['foot_in_gap'] == 1
    assert cell['foothold_share_of_failed'] == 0.5
    assert abs(cell['gait_share_of_runs'] - 1 / 3) < 1e-12
    assert '| a | nominal | 3 | 0.33 [' in ladder_markdown(table)
