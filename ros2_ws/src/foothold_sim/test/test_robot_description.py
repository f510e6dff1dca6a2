"""Foothold tracking from states, and the generated robot description."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from foothold_sim.footholds import FootholdTracker
from foothold_sim.robot_description import (
    FOOT_IDS,
    JOINT_NAMES,
    RobotParams,
    robot_urdf,
    write_robot_urdf,
)
from foothold_sim.state import FootState, RobotState

AIR = (0.0, 0.0, 0.5)


def make_state(time_s: float, contacts: dict[str, tuple], force_n: float = 50.0) -> RobotState:
    """A state where the feet named in `contacts` touch at the given points with `force_n`."""
    feet = tuple(FootState(foot_id=f, in_contact=f in contacts,
                           contact_position_m=contacts.get(f, AIR),
                           foot_orientation_xyzw=(0.0, 0.0, 0.0, 1.0),
                           contact_force_n=(0.0, 0.0, force_n if f in contacts else 0.0),
                           contact_torque_nm=(0.0, 0.0, 0.0))
                 for f in FOOT_IDS)
    zeros = (0.0,) * 12
    return RobotState(time_s, (0.0, 0.0, 0.4), (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, (0.0,) * 3,
                      JOINT_NAMES, zeros, zeros, zeros, feet)


def test_slip_is_touchdown_to_liftoff_distance():
    tracker = FootholdTracker(contact_gap_s=0.02)
    done = []
    done += tracker.update(make_state(0.00, {'LF': (1.0, 0.0, 0.0)}))
    done += tracker.update(make_state(0.10, {'LF': (1.05, 0.0, 0.0)}))
    done += tracker.update(make_state(0.20, {'LF': (1.03, 0.0, 0.0)}))
    done += tracker.update(make_state(0.21, {}))  # a 10 ms gap is flicker, not a lift-off
    assert done == []
    done += tracker.update(make_state(0.25, {}))
    assert len(done) == 1
    foothold = done[0]
    assert foothold.foot_id == 'LF'
    assert (foothold.touchdown_time_s, foothold.liftoff_time_s) == (0.0, 0.2)
    assert foothold.slip_m == pytest.approx(0.03)
    assert foothold.max_deviation_m == pytest.approx(0.05)


def test_liftoff_point_is_the_last_loaded_contact():
    tracker = FootholdTracker()
    tracker.update(make_state(0.00, {'RF': (0.0, 0.0, 0.0)}))
    tracker.update(make_state(0.10, {'RF': (0.01, 0.0, 0.0)}))
    tracker.update(make_state(0.11, {'RF': (0.035, 0.0, 0.02)}, force_n=3.0))  # side scrape
    done = tracker.update(make_state(0.20, {}))
    assert done[0].slip_m == pytest.approx(0.01)
    assert done[0].liftoff_time_s == 0.10


def test_flush_closes_open_stances():
    tracker = FootholdTracker()
    tracker.update(make_state(0.0, {'RH': (0.0, 0.0, 0.0), 'RF': (1.0, 1.0, 0.0)}))
    assert sorted(f.foot_id for f in tracker.flush()) == ['RF', 'RH']
    assert tracker.flush() == []


def test_urdf_is_starleth_sized():
    params = RobotParams()
    assert params.total_mass_kg == pytest.approx(23.0)
    root = ET.fromstring(robot_urdf(params))
    revolute = [j.get('name') for j in root.iter('joint') if j.get('type') == 'revolute']
    assert tuple(revolute) == JOINT_NAMES
    mass = sum(float(m.get('value')) for m in root.iter('mass'))
    assert mass == pytest.approx(params.total_mass_kg)
    efforts = {float(lim.get('effort')) for lim in root.iter('limit')}
    assert efforts == {params.joint_torque_limit_nm}
    spheres = [s for c in root.iter('collision') for s in c.iter('sphere')]
    assert len(spheres) == 4 and float(spheres[0].get('radius')) == 0.025


def test_knees_form_an_x_configuration():
    params = RobotParams()
    assert [params.knee_sign(f) for f in FOOT_IDS] == [-1.0, -1.0, 1.0, 1.0]  # fore backward


def test_urdf_cache_file_is_reused(tmp_path):
    first = write_robot_urdf(cache_dir=tmp_path)
    assert write_robot_urdf(cache_dir=tmp_path) == first
    other = write_robot_urdf(RobotParams(base_mass_kg=16.0), cache_dir=tmp_path)
    assert other != first and other.read_text() != first.read_text()
