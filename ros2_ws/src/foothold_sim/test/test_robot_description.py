"""The generated robot description."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from foothold_sim.robot_description import (
    FOOT_IDS,
    JOINT_NAMES,
    RobotParams,
    robot_urdf,
    write_robot_urdf,
)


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
