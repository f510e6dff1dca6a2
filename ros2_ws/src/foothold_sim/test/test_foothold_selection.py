"""Foothold selection without ROS: a scorer function in, a foothold out."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from foothold_sim.foothold_selection import (
    FootholdSelector,
    SelectionConfig,
    SwingContext,
    SwingState,
    candidate_offsets,
)
from foothold_sim.gait import CrawlGait
from foothold_sim.robot_description import FOOT_IDS

EDGE_X_M = 0.40  # a planted step edge across the walking direction
EDGE_SLIP_M = 0.03  # what a scorer predicts on the edge
EDGE_HALF_WIDTH_M = 0.025  # foot radius plus a little: the ball touches both levels


def edge_scorer(foot: str, heading: float, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slip on the planted edge, nothing elsewhere."""
    on_edge = np.abs(xy[:, 0] - EDGE_X_M) < EDGE_HALF_WIDTH_M
    return np.where(on_edge, EDGE_SLIP_M, 0.0), np.ones(len(xy), bool)


def front_right_context(nominal_x_m: float = EDGE_X_M) -> SwingContext:
    """RF about to swing, the robot standing around the origin facing +x."""
    feet = np.array([[0.28, 0.20], [0.28, -0.20], [-0.28, 0.20], [-0.28, -0.20]])
    leg = FOOT_IDS.index('RF')
    return SwingContext(
        leg=leg,
        nominal_xy=np.array([nominal_x_m, -0.20]),
        heading_rad=0.0,
        feet_xy=feet,
        stance_point_xy=feet[leg].copy(),
        next_legs=(FOOT_IDS.index('LH'), FOOT_IDS.index('LF')),
    )


def test_grid_is_the_documented_7_by_7_disc_with_nominal_first():
    offsets = candidate_offsets(SelectionConfig())
    assert np.array_equal(offsets[0], [0.0, 0.0])
    assert len(offsets) == 29  # the 7 x 7 grid at 2 cm within the 6 cm disc
    assert np.max(np.hypot(offsets[:, 0], offsets[:, 1])) <= 0.06 + 1e-9


def test_selector_avoids_a_planted_step_edge_and_stays_in_reach():
    selector = FootholdSelector(edge_scorer)
    context = front_right_context()
    assert edge_scorer('RF', 0.0, context.nominal_xy[None])[0][0] == EDGE_SLIP_M  # hits edge
    chosen = selector(context)
    assert abs(chosen[0] - EDGE_X_M) >= EDGE_HALF_WIDTH_M
    assert np.hypot(*(chosen - context.stance_point_xy)) <= selector.config.reach_m
    # the cheapest way off the edge: the nearest clean grid column, straight ahead or back
    assert np.hypot(*(chosen - context.nominal_xy)) == pytest.approx(0.04)
    record = selector.history[-1]
    assert record.nominal_slip_m == EDGE_SLIP_M and record.chosen_slip_m == 0.0


def test_constant_scorer_keeps_the_nominal_foothold():
    selector = FootholdSelector(lambda f, h, xy: (np.full(len(xy), 0.01), np.ones(len(xy), bool)))
    context = front_right_context(0.30)
    assert np.array_equal(selector(context), context.nominal_xy)


def test_unreachable_and_unstable_candidates_are_dropped():
    selector = FootholdSelector(edge_scorer, SelectionConfig(reach_m=0.05))
    points = selector.feasible(front_right_context(0.30))
    stance = front_right_context().stance_point_xy
    assert np.all(np.hypot(*(points[1:] - stance).T) <= 0.05 + 1e-9)
    # a foot pulled under the body would make the next triangle (RF, LF, RH) too thin
    squeezed = FootholdSelector(edge_scorer, SelectionConfig(support_margin_m=0.2))
    assert len(squeezed.feasible(front_right_context(0.30))) == 1  # only the nominal


def test_failing_scorer_falls_back_to_the_nominal():
    def broken(foot, heading, xy):
        raise TimeoutError('scorer did not answer')

    selector = FootholdSelector(broken)
    context = front_right_context()
    assert np.array_equal(selector(context), context.nominal_xy)
    assert 'did not answer' in selector.history[-1].fallback


def test_a_scorer_that_takes_state_gets_the_swing_state_and_a_plain_one_still_works():
    feet_xyz = np.array([[0.28, 0.2, 0.03], [0.28, -0.2, 0.0], [-0.28, 0.2, 0], [-0.28, -0.2, 0]])
    quaternion = np.array([0.0, 0.05, 0.0, 0.99875])
    context = dataclasses.replace(
        front_right_context(), feet_xyz=feet_xyz, body_quaternion_xyzw=quaternion
    )
    seen: list[SwingState | None] = []

    def state_scorer(foot, heading, xy, state=None):
        seen.append(state)
        return edge_scorer(foot, heading, xy)

    assert np.array_equal(
        FootholdSelector(state_scorer)(context), FootholdSelector(edge_scorer)(context)
    )
    np.testing.assert_array_equal(seen[0].feet_xyz, feet_xyz)
    np.testing.assert_array_equal(seen[0].body_quaternion_xyzw, quaternion)
    FootholdSelector(state_scorer)(front_right_context())  # a gait that gives no state
    assert seen[1] is None


def test_gait_asks_the_selector_before_each_swing():
    from foothold_sim.gait import GaitObservation, Phase

    gait = CrawlGait()
    seen = []

    def selector(context: SwingContext) -> np.ndarray:
        seen.append(context)
        return context.nominal_xy + np.array([0.02, 0.0])

    gait.foothold_selector = selector
    q = gait.nominal_joint_positions()
    feet = gait.nominal_feet_m
    feet[:, 2] = 0.0
    obs = GaitObservation(0.0, np.array([0.0, 0.0, 0.34]), np.eye(3), q, feet, np.full(4, 60.0))
    gait.reset(obs)
    gait.set_command(0.05)
    for k in range(1, 200):
        obs = GaitObservation(
            k * 0.005, obs.base_position_m, obs.base_rotation, q, feet, obs.foot_normal_forces_n
        )
        gait.update(obs)
        if gait.phase is Phase.SWING:
            break
    assert len(seen) == 1 and FOOT_IDS[seen[0].leg] == 'RF'
    assert gait._swing['target'][0] == pytest.approx(seen[0].nominal_xy[0] + 0.02)
    state = seen[0].robot_state()  # the ball centres and the (level) trunk at the swing
    np.testing.assert_array_equal(state.feet_xyz, feet)
    np.testing.assert_allclose(state.body_quaternion_xyzw, [0.0, 0.0, 0.0, 1.0])
