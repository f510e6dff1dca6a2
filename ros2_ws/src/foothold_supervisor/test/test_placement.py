"""Rim placements: on the 9.9 m circle, facing the centre, repeatable from the seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foothold_supervisor.errors import SupervisorConfigError
from foothold_supervisor.placement import RIM_DIAMETER_M, RimPlacer, rim_placement


def test_placements_lie_on_the_rim():
    placer = RimPlacer(seed=3)
    for _ in range(200):
        p = placer.next()
        assert math.hypot(p.x_m, p.y_m) == pytest.approx(RIM_DIAMETER_M / 2.0)


def test_placements_face_the_centre():
    placer = RimPlacer(seed=4, rim_diameter_m=2.0)
    for _ in range(200):
        p = placer.next()
        heading = np.array([math.cos(p.yaw_rad), math.sin(p.yaw_rad)])
        to_centre = -np.array([p.x_m, p.y_m]) / math.hypot(p.x_m, p.y_m)
        assert heading @ to_centre == pytest.approx(1.0)
        assert -math.pi <= p.yaw_rad <= math.pi


def test_same_seed_same_sequence_other_seed_other_sequence():
    a, b, c = RimPlacer(seed=11), RimPlacer(seed=11), RimPlacer(seed=12)
    seq_a, seq_b, seq_c = ([p.next() for _ in range(20)] for p in (a, b, c))
    assert seq_a == seq_b
    assert seq_a != seq_c


def test_placements_cover_the_whole_circle():
    placer = RimPlacer(seed=5)
    angles = [math.atan2(p.y_m, p.x_m) for p in (placer.next() for _ in range(400))]
    counts, _ = np.histogram(angles, bins=8, range=(-math.pi, math.pi))
    assert counts.min() > 20  # about 50 expected per octant


def test_uses_the_given_generator_only():
    rng = np.random.default_rng(0)
    np.random.seed(1)
    before = np.random.get_state()[1].copy()
    rim_placement(rng)
    assert (np.random.get_state()[1] == before).all()


@pytest.mark.parametrize('diameter_m', [0.0, -1.0, math.nan])
def test_bad_diameter_is_refused(diameter_m):
    with pytest.raises(SupervisorConfigError, match='rim_diameter_m'):
        RimPlacer(seed=0, rim_diameter_m=diameter_m)
