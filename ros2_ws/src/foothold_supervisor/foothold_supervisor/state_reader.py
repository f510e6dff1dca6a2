"""The fields of a serialized QuadrupedState the robot supervisor judges, read at fixed offsets.

Stamp, status, body x/y and orientation, and each foot's contact flag and contact x/y: one
struct unpack of 21 values (foothold_msgs_py.state_fields) instead of a full decode.
"""

from __future__ import annotations

from typing import NamedTuple

from foothold_msgs_py.state_fields import FieldReader, StateOffsets
from foothold_supervisor.deviation import StateSample

STATUS_OK = 0  # foothold_msgs/QuadrupedState.STATUS_OK (tests check they agree)
_ORIENTATION_AT = 24  # bytes after the body start: x, y, z of the position come first
_FOOT_VALUES = 3  # in_contact, contact x, contact y


def _judged_fields(offsets: StateOffsets) -> list[tuple[int, str]]:
    feet = []
    for contact, vectors in zip(offsets.feet_in_contact, offsets.feet_vectors):
        feet += [(contact, '?'), (vectors, '2d')]
    return [
        (offsets.stamp, 'iI'),
        (offsets.status, 'B'),
        (offsets.body, '2d'),
        (offsets.body + _ORIENTATION_AT, '4d'),
        *feet,
    ]


_READER = FieldReader(_judged_fields)


class JudgedState(NamedTuple):
    """What the supervisor needs of one state (values as decode_quadruped_state gives them)."""

    stamp_sec: int
    stamp_nanosec: int
    status: int
    x_m: float
    y_m: float
    qx: float
    qy: float
    qz: float
    qw: float
    feet: tuple  # (in_contact, contact x, contact y) per foot, flat

    @property
    def stamp_s(self) -> float:
        """Header stamp in seconds (the same float as StateView.stamp_s)."""
        return self.stamp_sec + self.stamp_nanosec * 1e-9

    def sample(self, origin_ns: int = 0) -> StateSample:
        """The deviation monitor's sample; its stamp counts whole nanoseconds from `origin_ns`.

        A run's thresholds then fall on the same sample whatever sim time the run started at
        (float sums of absolute times round differently).
        """
        feet = self.feet
        stamp_ns = self.stamp_sec * 1_000_000_000 + self.stamp_nanosec
        return StateSample(
            stamp_s=(stamp_ns - origin_ns) * 1e-9,
            status_ok=self.status == STATUS_OK,
            x_m=self.x_m,
            y_m=self.y_m,
            orientation_xyzw=(self.qx, self.qy, self.qz, self.qw),
            feet_in_contact=feet[0::_FOOT_VALUES],
            feet_xy_m=tuple(feet[i + 1 : i + 3] for i in range(0, len(feet), _FOOT_VALUES)),
        )


def read_judged_state(data: bytes) -> JudgedState:
    """The judged fields of serialized QuadrupedState `data`; StateDecodeError if corrupt."""
    values = _READER.read(data)
    return JudgedState(*values[:9], values[9:])
