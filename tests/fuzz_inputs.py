"""A seeded generator of random and hostile inputs for the nodes' topics and services.

Plain Python (no ROS), so the mix is reproducible from the seed alone: NaN, infinities,
huge and tiny numbers, empty, long, unicode and control-character strings, path tricks, and
ordinary values in between (a fuzzer that only sends garbage never reaches the deep paths).
"""

from __future__ import annotations

import random
import string

HOSTILE_FLOATS = (
    float('nan'),
    float('inf'),
    float('-inf'),
    1e308,
    -1e308,
    5e-324,
    -0.0,
    0.0,
    1e9,
    -1e9,
)
HOSTILE_STRINGS = (
    '',
    '*',
    '../etc',
    '/abs',
    '.hidden',
    'a' * 300,
    'x' * 64,
    'x' * 65,
    'ünïcødé_地形',
    'tab\there',
    'new\nline',
    'nul\x00byte',
    'emoji_🦶',
    'terrain_000',
    'terrain_999',
    'run label',
    '%s%n',
    'A-z_0-9',
)
GOOD_TERRAIN_ID = 'terrain_000'


class HostileInputs:
    """Draws inputs from a seeded random.Random; about half hostile, half plausible."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)

    def number(self, plausible_range: float) -> float:
        """A hostile float, or a plausible one in [-range, range]."""
        if self.rng.random() < 0.5:
            return self.rng.choice(HOSTILE_FLOATS)
        return self.rng.uniform(-plausible_range, plausible_range)

    def text(self) -> str:
        """A hostile string, a random one, or the good terrain id."""
        roll = self.rng.random()
        if roll < 0.5:
            return self.rng.choice(HOSTILE_STRINGS)
        if roll < 0.8:
            alphabet = string.printable + 'äö地形🦶'
            return ''.join(self.rng.choice(alphabet) for _ in range(self.rng.randint(0, 80)))
        return GOOD_TERRAIN_ID

    def parameter_value(self) -> object:
        """A value for real_time_factor: hostile floats, wrong types, or a fast valid one."""
        roll = self.rng.random()
        if roll < 0.5:
            return self.rng.choice(HOSTILE_FLOATS + (-1.0, 1001.0))
        if roll < 0.7:
            return self.rng.choice(('fast', True, 3, [1.0, 2.0]))
        # Valid values stay >= 1 or 0: a tiny factor would slow the graph to a crawl.
        return self.rng.choice((0.0, 1.0, 10.0, 1000.0))

    def choice(self, options):
        """One of `options`."""
        return self.rng.choice(options)
