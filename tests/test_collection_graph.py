"""End to end: the real three-node graph on a small generated terrain writes valid runs."""

from __future__ import annotations

import json
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
from collection_graph import start_collection_graph
from ros_graph import GraphHarness
from rosbags.highlevel import AnyReader

from foothold_msgs_py.run_files import (
    find_recordings,
    recording_of,
    recording_path,
    recording_suffix,
)
from foothold_recorder.precision import rounded
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, load_terrain, save_terrain
from foothold_testing.graph_calls import BAG_PLAYER, call, start_recorder
from foothold_testing.synthetic_recordings import without_swing_targets
from foothold_testing.viewer_js import decode_bag

TERRAIN_SIZE_PX = 513  # 5.12 m: small, so the rim is scaled down with it
RIM_DIAMETER_M = 3.0
# Forced deviation: the crawl does not cover 1 m in 4 s, so every run ends with `no_movement`
# after the settle time plus 4 s of sim time, and a bounded test sees several completed runs.
FORCED = {
    'rim_diameter_m': RIM_DIAMETER_M,
    'no_movement_timeout_s': 4.0,
    'no_movement_distance_m': 1.0,
}
GRAPH_WALL_S = 45.0
MIN_RUNS = 2
# A contact point is the mean of the ball's contact points on 1 cm triangles: it lies on the
# surface up to the triangulation and the foot's penetration.
SURFACE_TOLERANCE_M = 0.01
# /tf composes the URDF joints at the recorded joint angles. The simulator's ball centre is
# PyBullet's link state, computed inside the last physics step before the joints moved: it
# lags one physics step (2.5 ms): a stance foot barely moves in it, a swinging one up to 6 mm.
STANCE_FOOT_TOLERANCE_M = 2e-3  # a stance foot that slips moves up to ~1 mm in one step
SWING_FOOT_TOLERANCE_M = 0.02  # a wrong joint angle or axis is off by 10 cm and more
FEET = ('LF', 'RF', 'LH', 'RH')


@pytest.fixture(scope='module')
def collected(tmp_path_factory) -> dict:
    """Run one graph until it has completed MIN_RUNS runs (or GRAPH_WALL_S passed)."""
    root = tmp_path_factory.mktemp('collection')
    terrain = generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=11)
    terrain_png = save_terrain(terrain, root / 'terrains')
    out = root / 'worker' / 'recordings'
    graph = GraphHarness(root)
    try:
        # The states in the bags too: the tests replay them and hold /tf against them.
        start_collection_graph(
            graph,
            terrain_png,
            out,
            seed=5,
            supervisor_params=FORCED,
            recorder_params={'bag_states': 'true'},
        )
        deadline = time.monotonic() + GRAPH_WALL_S
        while time.monotonic() < deadline and len(list(find_recordings(out))) < MIN_RUNS:
            if any(p.poll() is not None for p in graph.processes.values()):
                break  # a node died: the assertions below show its log
            time.sleep(0.5)
        logs = {name: graph.log(name) for name in graph.processes}
    finally:
        graph.stop()
    return {
        'terrain_png': terrain_png,
        'out': out,
        'logs': logs,
        'status': json.loads((out.parent / 'status.json').read_text()),
    }


def test_graph_completes_runs_with_footholds_on_the_terrain(collected):
    runs = list(find_recordings(collected['out']))
    assert len(runs) >= MIN_RUNS, collected['logs']
    terrain = load_terrain(collected['terrain_png'])
    recordings = [read_recording(path) for path in runs]  # validates the documented schema
    footholds = [f for r in recordings for f in r.footholds]
    assert len(footholds) >= 4 * MIN_RUNS
    touchdown = np.array([f.foot_position[0] for f in footholds])
    surface = terrain.height_at(touchdown[:, 0], touchdown[:, 1])
    assert np.abs(touchdown[:, 2] - surface).max() < SURFACE_TOLERANCE_M
    for recording in recordings:
        assert recording.meta.terrain_id == terrain.terrain_id
        assert recording.meta.message_drops.get('sequence_gap', 0) == 0


def test_forced_deviation_ends_runs_with_its_reason(collected):
    clean_stops = [read_recording(p).meta.stop_reason for p in find_recordings(collected['out'])]
    # The last run may be closed by the shutdown at the end of the test.
    assert clean_stops.count('no_movement') >= MIN_RUNS - 1, clean_stops
    assert collected['status']['runs_completed'] >= MIN_RUNS - 1
    assert collected['status']['last_stop_reason'] in ('no_movement', None)


def test_bags_are_read_by_the_independent_rosbags_reader(collected):
    bag = sorted(collected['out'].glob('*.mcap'))[0]
    recording = read_recording(recording_path(bag.parent, bag.stem))
    with AnyReader([bag]) as reader:
        (state_connection,) = [c for c in reader.connections if c.topic == '/quadruped_state']
        states = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages(connections=[state_connection])
        ]
    assert len(states) == len(recording.global_track.timestamps)
    assert [foot.foot_id for foot in states[0].feet] == ['LF', 'RF', 'LH', 'RH']
    assert states[-1].body_pose.position.x == pytest.approx(
        recording.global_track.body_position[-1][0]
    )


def test_replaying_a_simulated_run_gives_the_same_footholds(
    collected, ros_graph, ros_node, tmp_path: Path
):
    from foothold_msgs.srv import StartRecording, StopRecording

    bag = sorted(collected['out'].glob('*.mcap'))[0]
    original = read_recording(recording_path(bag.parent, bag.stem))
    start_recorder(ros_graph, tmp_path / 'replay')
    assert call(
        ros_node,
        StartRecording,
        'start_recording',
        StartRecording.Request(terrain_id=original.meta.terrain_id),
    ).success
    player = ros_graph.start(
        'bag_player', [BAG_PLAYER, '--ros-args', '-p', f'bag:={bag}', '-p', 'rate:=0.0']
    )
    assert player.wait(timeout=60) == 0, ros_graph.log('bag_player')
    stopped = call(
        ros_node, StopRecording, 'stop_recording', StopRecording.Request(reason='replayed')
    )
    replayed = read_recording(next(Path(p) for p in stopped.paths_written if recording_suffix(p)))
    assert len(replayed.footholds) == len(original.footholds) > 0
    assert replayed.footholds == without_swing_targets(original.footholds)


def test_viewer_topics_decode_with_foxgloves_own_libraries(collected):
    """What Foxglove shows: every foot frame chains to world where the simulator put the foot,
    one sphere per recorded foothold at its touchdown, and a URDF naming every frame."""
    bag = sorted(collected['out'].glob('*.mcap'))[0]
    recording = read_recording(recording_of(bag.parent, bag.stem))
    report = decode_bag(bag)

    assert report['profile'] == 'ros2'
    for topic in ('/tf', '/joint_states', '/robot_description', '/footholds', '/terrain'):
        channel = report['channels'][topic]
        assert (channel['schemaEncoding'], channel['messageEncoding']) == ('ros2msg', 'cdr')
        assert report['counts'][topic] > 0
    assert report['counts']['/robot_description'] == 1
    assert 'durability: 1' in report['channels']['/robot_description']['qos']  # transient local

    urdf = ElementTree.fromstring(report['robotDescription'])
    links = {link.get('name') for link in urdf.findall('link')}
    samples = [s for s in report['tfSamples'] if s['state'] is not None]
    assert len(samples) >= 10
    for sample in samples:
        assert sorted(sample['feet']) == [f'{foot}_FOOT' for foot in sorted(FEET)]
        for foot in FEET:
            chained = sample['feet'][f'{foot}_FOOT']
            assert chained['chain'][-1] == 'world' and set(chained['chain'][:-1]) <= links
            state = sample['state'][foot]
            error = np.linalg.norm(np.subtract(chained['pose'], state['position']))
            tolerance = STANCE_FOOT_TOLERANCE_M if state['inContact'] else SWING_FOOT_TOLERANCE_M
            assert error < tolerance, (sample['stamp'], foot, state['inContact'], error)

    markers = report['markers']
    assert [m['id'] for m in markers] == [f.index for f in recording.footholds]
    for marker, foothold in zip(markers, recording.footholds):
        assert (marker['frame'], marker['type']) == ('world', 2)  # a sphere
        # the marker has the state's float64, the JSON its float32 (recording format 4)
        assert list(rounded(marker['position'])) == list(foothold.foot_position[0])
    assert report['lastCloud']['fields'] == ['x', 'y', 'z'] and report['lastCloud']['width'] > 0
