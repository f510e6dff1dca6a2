"""Closed loop over ROS: the scorer node, the simulator's wait, a guided run."""

from __future__ import annotations

from foothold_testing.learning_campaign import (
    campaign_fixture,  # noqa: F401 (fixture, OMP env)
    state_campaign_fixture,  # noqa: F401 (fixture)
)

# isort: split
import math
import time
from pathlib import Path

import numpy as np
import pytest
from collection_graph import executable, start_collection_graph
from ros_graph import GraphHarness
from rosbags.highlevel import AnyReader

from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_msgs_py.run_files import bag_is_whole, bag_path, find_recordings, run_stem
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import (
    TerrainConfig,
    generate_terrain,
    load_terrain,
    save_terrain,
)
from foothold_testing.graph_calls import DISCOVERY_TIMEOUT_S, call, spin_until

TERRAIN_SIZE_PX = 513
SLOW_SCORER_S = 0.4
STANDINS = Path(__file__).resolve().parent / 'standins'
GUIDED_WALL_S = 60.0


@pytest.fixture
def terrain_png(tmp_path: Path) -> Path:
    """A small rough terrain with 9 cm steps."""
    config = TerrainConfig(size_px=TERRAIN_SIZE_PX, step_height_m=0.09)
    return save_terrain(generate_terrain(config, seed=13), tmp_path / 'terrains')


def score_request(foot: str, heading: float, xy: np.ndarray):
    from geometry_msgs.msg import Point

    from foothold_msgs.srv import ScoreFootholds

    return ScoreFootholds.Request(
        foot_id=foot,
        heading=heading,
        candidates=[Point(x=float(x), y=float(y), z=0.0) for x, y in xy],
    )


def start_scorer(ros_graph: GraphHarness, terrain_png: Path, models: Path) -> None:
    """The scorer node with the cnn of a models folder."""
    ros_graph.start(
        'scorer',
        [
            executable('foothold_learning', 'scorer'),
            '--ros-args',
            '-p',
            f'terrain_file:={terrain_png}',
            '-p',
            'model:=cnn',
            '-p',
            f'models:={models}',
        ],
    )


def test_scorer_node_answers_like_the_offline_scorer_and_lives_through_bad_requests(
    ros_graph: GraphHarness, ros_node, terrain_png: Path, campaign
):
    from nav_msgs.msg import OccupancyGrid
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile

    from foothold_msgs.srv import ScoreFootholds

    start_scorer(ros_graph, terrain_png, campaign.models)
    grids = []
    ros_node.create_subscription(
        OccupancyGrid,
        'foothold_scores',
        grids.append,
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    xy = np.array([[0.1, 0.2], [0.12, 0.2], [-1.0, 0.5], [30.0, 0.0]])
    answer = call(ros_node, ScoreFootholds, 'score_footholds', score_request('LH', 0.7, xy))
    assert answer.success, answer.message + ros_graph.log('scorer')
    offline = make_scorer('cnn', TerrainHeightSource(load_terrain(terrain_png)), campaign.models)
    expected, valid = offline('LH', 0.7, xy)
    assert answer.model == 'cnn' and list(answer.valid) == valid.tolist() == [1, 1, 1, 0]
    assert np.allclose(np.array(answer.predicted_slip_m)[:3], expected[:3], atol=1e-6)
    for bad, reason in (
        (score_request('LH', 0.0, np.zeros((0, 2))), 'no candidates'),
        (score_request('LH', math.nan, xy), 'not finite'),
        (score_request('XX', 0.0, xy), 'unknown foot_id'),
    ):
        refused = call(ros_node, ScoreFootholds, 'score_footholds', bad)
        assert not refused.success and reason in refused.message
    again = call(ros_node, ScoreFootholds, 'score_footholds', score_request('RF', 0.7, xy))
    assert again.success and ros_graph.processes['scorer'].poll() is None  # the node lives
    assert spin_until(ros_node, lambda: grids, DISCOVERY_TIMEOUT_S)
    grid = grids[-1]
    assert grid.header.frame_id == 'world' and grid.info.resolution == pytest.approx(0.02)
    assert set(grid.data) <= set(range(-1, 101))
    # Candidates 1e308 m or a kilometre apart: the grid of the last request once needed
    # billions of cells (or an index overflowed) and the node died in its timer.
    far = np.array([[1e308, 0.0], [-1e308, 0.0], [0.1, 0.2], [1e3, 1e3]])
    answer = call(ros_node, ScoreFootholds, 'score_footholds', score_request('LF', 0.0, far))
    assert answer.success and list(answer.valid) == [0, 0, 1, 0], answer.message
    one_cell = lambda: grids and grids[-1].info.width == 1  # noqa: E731 (the one valid point)
    assert spin_until(ros_node, one_cell, DISCOVERY_TIMEOUT_S), ros_graph.log('scorer')
    rate = Parameter('grid_rate_hz', value=10.0).to_parameter_msg()
    answer = call(
        ros_node, SetParameters, '/scorer/set_parameters', SetParameters.Request(parameters=[rate])
    )
    assert not answer.results[0].successful and 'read at start only' in answer.results[0].reason
    assert ros_graph.processes['scorer'].poll() is None


def test_the_robot_state_travels_in_the_service_to_a_state_model(
    ros_graph: GraphHarness, ros_node, terrain_png: Path, state_campaign
):
    from foothold_msgs.srv import ScoreFootholds
    from foothold_sim.foothold_selection import SwingState

    models = state_campaign.state_models
    start_scorer(ros_graph, terrain_png, models)
    xy = np.array([[0.1, -0.2], [0.12, -0.18]])
    feet = np.array([[0.1, 0.2, 0.05], [0.1, -0.2, 0.05], [-0.5, 0.2, 0.04], [-0.5, -0.2, 0.04]])
    rolled = np.array([math.sin(0.06), 0.0, math.sin(0.3), math.cos(0.06) * math.cos(0.3)])
    rolled /= np.linalg.norm(rolled)
    request = score_request('RF', 0.6, xy)
    refused = call(ros_node, ScoreFootholds, 'score_footholds', request)  # a state model, no state
    assert not refused.success and 'reads the robot state' in refused.message
    request.has_state = True
    request.body_orientation_xyzw = rolled.tolist()
    request.feet_position_m = feet.ravel().tolist()
    answer = call(ros_node, ScoreFootholds, 'score_footholds', request)
    assert answer.success and answer.used_state, answer.message + ros_graph.log('scorer')
    assert answer.version == ScoreFootholds.Request.VERSION == 2
    offline = make_scorer('cnn', TerrainHeightSource(load_terrain(terrain_png)), models)
    expected, _ = offline('RF', 0.6, xy, state=SwingState(rolled, feet))
    assert np.allclose(answer.predicted_slip_m, expected, atol=1e-6)
    assert ros_graph.processes['scorer'].poll() is None


def test_simulator_waits_for_a_slow_scorer_without_advancing_time(
    ros_graph: GraphHarness, ros_node, terrain_png: Path
):
    from geometry_msgs.msg import Twist
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from foothold_msgs.msg import QuadrupedState

    ros_graph.start_python('slow_scorer', STANDINS / 'slow_scorer_standin.py', str(SLOW_SCORER_S))
    ros_graph.start(
        'simulator',
        [
            executable('foothold_sim', 'simulator'),
            '--ros-args',
            '-p',
            f'terrain_file:={terrain_png}',
            '-p',
            'foothold_selection:=/score_footholds',
        ],
    )
    arrivals = []
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(
        QuadrupedState,
        'quadruped_state',
        lambda m: arrivals.append(
            (time.monotonic(), m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
        ),
        keep_all,
    )
    cmd_vel = ros_node.create_publisher(Twist, 'cmd_vel', 10)
    assert spin_until(ros_node, lambda: len(arrivals) > 50, DISCOVERY_TIMEOUT_S), ros_graph.log(
        'simulator'
    )
    walk = Twist()
    walk.linear.x = 0.05
    for _ in range(5):
        cmd_vel.publish(walk)
        spin_until(ros_node, lambda: False, 0.1)
    answered = lambda: ros_graph.log('slow_scorer').count('answered')  # noqa: E731
    assert spin_until(ros_node, lambda: answered() >= 3, 30.0), ros_graph.log('simulator')
    wall = np.array([a[0] for a in arrivals])
    sim = np.array([a[1] for a in arrivals])
    gaps = np.flatnonzero(np.diff(wall) > 0.75 * SLOW_SCORER_S)
    assert len(gaps) >= 2, 'no state gap while the scorer was thinking'
    assert np.allclose(np.diff(sim)[gaps], 0.01)  # one state period across each wait
    assert np.allclose(np.diff(sim), 0.01)  # and simulated time never jumped


def _whole_runs(folder) -> list:
    """Recordings whose bag is whole too (the recorder closes the bag after the JSON)."""
    runs = []
    for recording in find_recordings(folder):
        bag = bag_path(recording.parent, run_stem(recording.name))
        if bag.is_file() and bag_is_whole(bag):
            runs.append(recording)
    return runs


def _grids(recording) -> list:
    """The /foothold_scores grids in a recording's bag."""
    with AnyReader([bag_path(recording.parent, run_stem(recording.name))]) as reader:
        return [
            reader.deserialize(raw, connection.msgtype)
            for connection, _, raw in reader.messages()
            if connection.topic == '/foothold_scores'
        ]


def test_guided_graph_walks_and_records_a_run(tmp_path: Path, terrain_png: Path):
    out = tmp_path / 'worker' / 'recordings'
    graph = GraphHarness(tmp_path)
    try:
        graph.start(
            'scorer',
            [
                executable('foothold_learning', 'scorer'),
                '--ros-args',
                '-p',
                f'terrain_file:={terrain_png}',
                '-p',
                'model:=heuristic',
            ],
        )
        start_collection_graph(
            graph,
            terrain_png,
            out,
            seed=2,
            supervisor_params={
                'rim_diameter_m': 3.0,
                'no_movement_timeout_s': 4.0,
                'no_movement_distance_m': 1.0,
            },
            simulator_params={'foothold_selection': '/score_footholds'},
        )
        deadline = time.monotonic() + GUIDED_WALL_S
        # A run that falls within a second can end before the recorder has discovered the
        # scorer's grid topic: wait for a whole run whose bag holds grids.
        while time.monotonic() < deadline and not any(map(_grids, _whole_runs(out))):
            if any(p.poll() is not None for p in graph.processes.values()):
                break
            time.sleep(0.5)
        logs = {name: graph.log(name) for name in graph.processes}
    finally:
        graph.stop()
    runs = _whole_runs(out)
    assert runs, logs
    recording = read_recording(runs[0])
    assert len(recording.footholds) >= 4, logs
    assert 'footholds chosen by /score_footholds' in logs['simulator']
    assert 'first request answered' in logs['scorer']
    # The run bags show the scorer's grids (viewer topics are on by default).
    grids = [grid for run in runs for grid in _grids(run)]
    assert grids, logs['recorder']
    for grid in grids:
        assert grid.header.frame_id == 'world' and grid.info.width > 0
        assert len(grid.data) == grid.info.width * grid.info.height
