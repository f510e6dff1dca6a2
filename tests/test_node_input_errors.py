"""Bad start-up input gives one line and no traceback: bag_player on bad bags, bad -p values.

Also the plain checks every node callback runs first (foothold_msgs_py.input_checks).
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from ros_graph import GraphHarness
from synthetic_states import crawl_states

from foothold_msgs_py.input_checks import (
    MAX_IDENTIFIER_CHARS,
    RejectionLog,
    identifier_problem,
    non_finite,
    reason_problem,
)
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_sim.pacing import checked_real_time_factor
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.graph_calls import BAG_PLAYER
from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable

SIMULATOR = node_executable(DEFAULT_INSTALL_DIR, 'foothold_sim', 'simulator')

NODE_EXIT_TIMEOUT_S = 30.0


@pytest.fixture(scope='module')
def bags(tmp_path_factory) -> dict[str, Path]:
    """A whole bag and its broken relatives."""
    root = tmp_path_factory.mktemp('bags')
    session = RecorderSession(RecorderConfig(root / 'runs'))
    session.start('terrain_000')
    for state in crawl_states(n_cycles=2):
        session.on_state(serialize_message(state))
    whole = session.stop('test').paths[1]
    data = whole.read_bytes()
    (root / 'cut.mcap').write_bytes(data[: len(data) // 2])
    (root / 'empty.mcap').write_bytes(b'')
    (root / 'text.mcap').write_text('not a bag\n')
    return {
        'whole': whole,
        'cut': root / 'cut.mcap',
        'empty': root / 'empty.mcap',
        'text': root / 'text.mcap',
        'missing': root / 'missing.mcap',
        'folder': root,
    }


@pytest.mark.parametrize(
    ('bag', 'rate', 'message'),
    [
        ('missing', '1.0', 'does not exist'),
        ('empty', '1.0', 'is empty'),
        ('text', '1.0', 'is not an MCAP file'),
        ('cut', '1.0', 'is truncated or corrupt'),
        ('whole', 'nan', 'rate out of range'),
    ],
)
def test_bag_player_refuses_bad_input_in_one_line(
    bags, tmp_path: Path, bag: str, rate: str, message: str
) -> None:
    graph = GraphHarness(tmp_path)
    try:
        done = subprocess.run(
            [BAG_PLAYER, '--ros-args', '-p', f'bag:={bags[bag]}', '-p', f'rate:={rate}'],
            env=graph.env,
            capture_output=True,
            text=True,
            timeout=NODE_EXIT_TIMEOUT_S,
        )
    finally:
        graph.stop()
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 1, done.stderr
    assert 'Traceback' not in done.stderr
    assert len(lines) == 1 and lines[0].startswith('bag_player: '), done.stderr
    assert message in lines[0]


@pytest.mark.parametrize(
    ('value', 'message'),
    [
        ('0.2', 'explore_radius_m'),  # the descriptor's range: 0 to the selector's reach
        ('-0.01', 'explore_radius_m'),
    ],
)
def test_simulator_refuses_an_explore_radius_beyond_the_selectors_reach(
    tmp_path: Path, value: str, message: str
) -> None:
    sidecar = save_terrain(generate_terrain(TerrainConfig(size_px=129), seed=1), tmp_path / 't')
    terrain = sidecar.with_suffix('.png')
    graph = GraphHarness(tmp_path)
    try:
        done = subprocess.run(
            [SIMULATOR, '--ros-args', '-p', f'terrain_file:={terrain}', '-p',
             f'explore_radius_m:={value}'],
            env=graph.env,
            capture_output=True,
            text=True,
            timeout=NODE_EXIT_TIMEOUT_S,
        )  # fmt: skip
    finally:
        graph.stop()
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode != 0, done.stderr
    assert 'Traceback' not in done.stderr
    assert len(lines) == 1 and lines[0].startswith('simulator: '), done.stderr
    assert message in lines[0] and '0.15' in lines[0], lines[0]


def test_non_finite_names_the_first_bad_value() -> None:
    assert non_finite(x=1.0, y=math.nan) == 'y=nan'
    assert non_finite(x=math.inf) == 'x=inf'
    assert non_finite(x=0.0, y=-1e308) is None


@pytest.mark.parametrize(
    ('value', 'fragment'),
    [
        ('', 'is empty'),
        ('a' * 300, 'has 300 characters'),
        ('*', 'characters other than'),
        ('../x', 'characters other than'),
        ('terrain 0', 'characters other than'),
        ('ünï', 'characters other than'),
        ('x' * (MAX_IDENTIFIER_CHARS + 1), 'at most'),
    ],
)
def test_identifiers_that_cannot_be_file_name_parts_are_refused(value: str, fragment: str) -> None:
    assert fragment in identifier_problem('terrain_id', value)


def test_good_identifiers_and_reasons_pass() -> None:
    assert identifier_problem('terrain_id', 'terrain_000') is None
    assert identifier_problem('run_label', '', allow_empty=True) is None
    assert identifier_problem('run_label', 'seed2_run0001-b') is None
    assert reason_problem('no_movement') is None
    assert 'control characters' in reason_problem('a\nb')
    assert 'characters; at most' in reason_problem('r' * 5000)


def test_rejections_are_counted_and_logged_once_per_cause() -> None:
    logged: list[str] = []
    log = RejectionLog(logged.append)
    for _ in range(3):
        log.reject('cmd_vel_not_finite', 'linear.x=nan')
    log.reject('reset_robot_not_finite', 'yaw=nan')
    assert log.counts == {'cmd_vel_not_finite': 3, 'reset_robot_not_finite': 1}
    assert len(logged) == 2 and 'further ones are counted' in logged[0]


@pytest.mark.parametrize('value', [math.nan, -1.0, math.inf, 1001.0, 'fast', True])
def test_real_time_factor_refuses_bad_values(value) -> None:
    with pytest.raises(ValueError, match='real_time_factor'):
        checked_real_time_factor(value)


def test_real_time_factor_accepts_its_range() -> None:
    assert [checked_real_time_factor(v) for v in (0, 0.5, 1000.0)] == [0.0, 0.5, 1000.0]


def test_recorder_keeps_only_finite_commands(tmp_path: Path) -> None:
    from geometry_msgs.msg import Twist

    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    bad, good = Twist(), Twist()
    bad.linear.x = math.nan
    good.linear.x = 0.1
    session.on_cmd_vel(serialize_message(good))
    session.on_cmd_vel(serialize_message(bad))
    for state in crawl_states(n_cycles=2):
        session.on_state(serialize_message(state))
    json_path = session.stop('test').paths[0]
    from foothold_recorder.recording import read_recording

    recording = read_recording(json_path)
    assert recording.meta.message_drops['cmd_vel_not_finite'] == 1
    assert recording.global_track.desired_speed == pytest.approx(0.1)
