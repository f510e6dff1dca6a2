"""The scorer service's plain side: the robot state in a request, and refusals as answers."""

from __future__ import annotations

from foothold_testing.learning_campaign import state_campaign_fixture  # noqa: F401 (fixture)

# isort: split
import numpy as np
import pytest

from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_learning.closed_loop.score_service import SERVICE_VERSION, ScoreHandler
from foothold_sim.foothold_selection import SwingState
from foothold_sim.terrain import Terrain

FEET = np.array([[0.3, 0.2, 0.025], [0.3, -0.2, 0.025], [-0.3, 0.2, 0.025], [-0.3, -0.2, 0.025]])
LEVEL = np.array([0.0, 0.0, 0.0, 1.0])
POINTS = np.array([[0.3, -0.2, 0.0], [0.32, -0.22, 0.0]])


@pytest.fixture
def source() -> TerrainHeightSource:
    return TerrainHeightSource(Terrain('flat', np.zeros((201, 201), dtype=np.float32), 0.01))


def test_a_state_model_scores_with_the_state_of_the_request(state_campaign, source):
    scorer = make_scorer('svr', source, state_campaign.state_models)
    handler = ScoreHandler(scorer)
    answer = handler.handle('RF', 0.0, POINTS, SwingState(LEVEL, FEET))
    assert answer.success and answer.used_state, answer.message
    expected, _ = scorer('RF', 0.0, POINTS[:, :2], state=SwingState(LEVEL, FEET))
    np.testing.assert_array_equal(answer.slip_m, expected)
    # a quaternion sent twice as long is the same rotation
    doubled = handler.handle('RF', 0.0, POINTS, SwingState(2.0 * LEVEL, FEET))
    np.testing.assert_allclose(doubled.slip_m, expected, atol=1e-12)
    rolled = np.array([np.sin(0.1), 0.0, 0.0, np.cos(0.1)])
    assert not np.allclose(
        handler.handle('RF', 0.0, POINTS, SwingState(rolled, FEET)).slip_m, expected
    )
    assert SERVICE_VERSION == 2


@pytest.mark.parametrize(
    ('foot', 'state', 'reason'),
    [
        ('RF', None, 'reads the robot state'),
        ('RF', SwingState(LEVEL, np.where(FEET == 0.3, np.nan, FEET)), 'NaN'),
        ('RF', SwingState(np.array([0.0, 0.0, np.inf, 1.0]), FEET), 'NaN or infinite'),
        ('RF', SwingState(np.zeros(4), FEET), 'not a rotation'),
        ('RF', SwingState(LEVEL, FEET[:3]), '4 x 3 foot positions'),
        ('FR', SwingState(LEVEL, FEET), 'unknown foot_id'),
    ],
)
def test_bad_requests_to_a_state_model_are_refused_with_the_reason(
    state_campaign, source, foot, state, reason
):
    handler = ScoreHandler(make_scorer('cnn', source, state_campaign.state_models))
    answer = handler.handle(foot, 0.0, POINTS, state)
    assert not answer.success and reason in answer.message, answer.message
    assert answer.slip_m.size == 0
    assert handler.handle('RF', 0.0, POINTS, SwingState(LEVEL, FEET)).success  # still serving


def test_a_patch_model_ignores_the_state_and_needs_none(state_campaign, source):
    handler = ScoreHandler(make_scorer('cnn', source, state_campaign.patch_models))
    plain = handler.handle('LH', 0.3, POINTS)
    rolled = np.array([np.sin(0.1), 0.0, 0.0, np.cos(0.1)])
    with_state = handler.handle('LH', 0.3, POINTS, SwingState(rolled, FEET))
    assert plain.success and with_state.success and not with_state.used_state
    np.testing.assert_array_equal(plain.slip_m, with_state.slip_m)
    nan_state = handler.handle('LH', 0.3, POINTS, SwingState(LEVEL * np.nan, FEET))
    assert not nan_state.success and 'NaN' in nan_state.message  # a bad state is still bad
