"""The recorder's foothold colours use the dataset's label: the same slip, foothold by foothold."""

from __future__ import annotations

import numpy as np

from foothold_learning.contract import loaded_bounds, slip_between
from foothold_recorder.viewer_topics import foothold_slip_m
from foothold_testing.synthetic_recordings import synthetic_recording


def test_display_slip_is_the_contract_label_of_each_stance():
    rng = np.random.default_rng(11)
    recording = synthetic_recording('terrain_000', 'run', '2026-01-01T00:00:00Z', 60, rng)
    footholds = recording.footholds
    lengths = np.array([f.n_samples for f in footholds])
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    forces = np.concatenate([f.force_profile for f in footholds])
    centres = np.concatenate([f.foot_centre for f in footholds])
    first, last = loaded_bounds(forces, starts, lengths)
    expected = slip_between(centres, first, last)
    shown = np.array([foothold_slip_m(f) for f in footholds])
    np.testing.assert_allclose(shown, expected, rtol=1e-12, atol=1e-15)
    assert (expected > 0.02).any() and (expected <= 0.02).any()  # both colours occur
