"""One recorded run in memory, its incremental builder, and its JSON writer and reader.

The file schema is the thesis's (Figure 3.3) and is documented in docs/recording_format.md.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import json
import math
import os
import sys
import zlib
from array import array
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from foothold_msgs_py.atomic_file import AtomicFile, FinalNameTakenError
from foothold_msgs_py.quadruped_state_cdr import FootView
from foothold_msgs_py.stance import CLOSE, CONTINUE, OPEN, STANCE_MIN_AIR_S, StanceTracker
from foothold_recorder.errors import (
    RecorderStateError,
    RecordingExistsError,
    RecordingFormatError,
)
from foothold_recorder.ndarray_json import decode_ndarray, encode_ndarray
from foothold_recorder.precision import STORED_DTYPE, compact, rounded

FORMAT_NAME = 'foothold_recording'
# 2: footholds carry foot_centre (the ball centre) and meta.terrain the terrain's png_sha256.
# 3: a foothold is one stance (foothold_msgs_py.stance: contact flicker does not cut it), and
#    carries the swing's nominal_target and commanded_target when the simulator sent them;
#    the document is written gzip-compressed as <run_id>.json.gz (plain .json still reads).
# 4: the physics arrays are float32 (foothold_recorder.precision), the stamps float64; the
#    run's bag no longer holds the state stream by default (the JSON is its one full copy).
FORMAT_VERSION = 4
READABLE_VERSIONS = (1, 2, 3, 4)  # version 1 loads with foot_centre and the terrain binding absent
GZIP_SUFFIX = '.gz'  # a writer given <name>.json.gz compresses; a reader looks at the bytes
_GZIP_MAGIC = b'\x1f\x8b'
# zlib level 6 (gzip's default): on a 262 s run (22 MB of JSON) 0.1 % larger than level 9 at
# 90 % of its CPU (1.2 s); level 1 is 4 % larger. Base64 float32 leaves about 0.53 of the text.
GZIP_LEVEL = 6
# Foot identifiers, in the order foothold_msgs/QuadrupedState lists its feet (FootState.msg).
FOOT_IDS = ('LF', 'RF', 'LH', 'RH')

# Array fields and their number of columns (0 = a 1-D array). SI units; read as float64,
# stored float32 where that is exact (format 4: every column but the timestamps).
FOOTHOLD_ARRAYS = {
    'timestamps': 0,  # s, sim time
    'foot_position': 3,  # m, world frame, contact point
    'foot_orientation': 4,  # quaternion x, y, z, w, world frame
    'force_profile': 3,  # N, world frame, acting on the foot
    'torque_profile': 3,  # N m, world frame, about the contact point
}
# Optional array (format 2; absent in version 1 and in runs rebuilt from version-1 bags).
FOOT_CENTRE = 'foot_centre'  # m, world frame, centre of the ball foot (FootState.foot_position)
# Optional (3,) vectors (format 3): the ball-centre foothold the swing before this stance was
# sent to (commanded) and the crawl's own one (nominal), world frame, m (SwingTarget.msg).
FOOTHOLD_TARGETS = ('nominal_target', 'commanded_target')
GLOBAL_ARRAYS = {
    'timestamps': 0,  # s, sim time
    'body_position': 3,  # m, world frame
    'body_quaternion': 4,  # x, y, z, w, world frame
    'twist_linear': 3,  # m/s, world frame
    'twist_angular': 3,  # rad/s, world frame
    'desired_speed': 0,  # m/s, commanded speed over ground
    'desired_direction': 0,  # rad, commanded heading in the body frame (0 = forward, + = left)
}


def _checked_array(value: Any, columns: int, rows: int | None, where: str) -> np.ndarray:
    """Return value as a float64 array of shape (rows,) or (rows, columns), or raise."""
    array = np.asarray(value, dtype=np.float64)
    expected = (array.shape[0] if array.ndim else -1,) + ((columns,) if columns else ())
    if array.ndim != len(expected) or array.shape != expected:
        want = '(K,)' if not columns else f'(K, {columns})'
        raise RecordingFormatError(f'{where}: shape {array.shape}, expected {want}')
    if rows is not None and array.shape[0] != rows:
        raise RecordingFormatError(f'{where}: {array.shape[0]} rows, expected {rows}')
    return array


def _arrays_equal(left: object, right: object, names: Iterable[str]) -> bool:
    """Compare the named array attributes of two objects exactly."""
    return all(np.array_equal(getattr(left, n), getattr(right, n)) for n in names)


@dataclass(frozen=True, eq=False)
class Foothold:
    """One stance of one foot (foothold_msgs_py.stance): its contact samples from touchdown to
    lift-off; a contact gap too short to be a swing is flicker and does not end it."""

    index: int
    foot_id: str
    timestamps: np.ndarray
    foot_position: np.ndarray
    foot_orientation: np.ndarray
    force_profile: np.ndarray
    torque_profile: np.ndarray
    touchdown_observed: bool = True  # False: the foot was already down when recording began
    liftoff_observed: bool = True  # False: the recording stopped during this stance
    foot_centre: np.ndarray | None = None  # (K, 3) ball centre; None: not recorded (format 1)
    nominal_target: np.ndarray | None = None  # (3,) the crawl's foothold; None: not sent
    commanded_target: np.ndarray | None = None  # (3,) where the swing was sent; None: not sent

    def __post_init__(self) -> None:
        where = f'foothold {self.index}'
        if self.foot_id not in FOOT_IDS:
            raise RecordingFormatError(f'{where}: foot_id {self.foot_id!r} not in {FOOT_IDS}')
        rows = None
        for name, columns in FOOTHOLD_ARRAYS.items():
            array = _checked_array(getattr(self, name), columns, rows, f'{where}.{name}')
            rows = array.shape[0]
            object.__setattr__(self, name, array)
        if self.foot_centre is not None:
            centre = _checked_array(self.foot_centre, 3, rows, f'{where}.{FOOT_CENTRE}')
            object.__setattr__(self, FOOT_CENTRE, centre)
        for name in FOOTHOLD_TARGETS:
            value = getattr(self, name)
            if value is not None:
                target = np.asarray(value, dtype=np.float64)
                if target.shape != (3,):
                    raise RecordingFormatError(
                        f'{where}.{name}: shape {target.shape}, expected (3,)'
                    )
                object.__setattr__(self, name, target)

    @property
    def n_samples(self) -> int:
        """Number of stance samples."""
        return int(self.timestamps.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Foothold):
            return NotImplemented
        return (
            (self.index, self.foot_id, self.touchdown_observed, self.liftoff_observed)
            == (other.index, other.foot_id, other.touchdown_observed, other.liftoff_observed)
            and _arrays_equal(self, other, FOOTHOLD_ARRAYS)
            and (self.foot_centre is None) == (other.foot_centre is None)
            and (self.foot_centre is None or np.array_equal(self.foot_centre, other.foot_centre))
            and all(_optional_equal(getattr(self, n), getattr(other, n)) for n in FOOTHOLD_TARGETS)
        )


def _optional_equal(left: np.ndarray | None, right: np.ndarray | None) -> bool:
    """Both absent, or both present and equal."""
    if left is None or right is None:
        return left is None and right is None
    return np.array_equal(left, right)


@dataclass(frozen=True, eq=False)
class GlobalTrack:
    """The body state and the desired command at every recorded sample."""

    timestamps: np.ndarray
    body_position: np.ndarray
    body_quaternion: np.ndarray
    twist_linear: np.ndarray
    twist_angular: np.ndarray
    desired_speed: np.ndarray
    desired_direction: np.ndarray

    def __post_init__(self) -> None:
        rows = None
        for name, columns in GLOBAL_ARRAYS.items():
            array = _checked_array(getattr(self, name), columns, rows, f'global.{name}')
            rows = array.shape[0]
            object.__setattr__(self, name, array)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GlobalTrack):
            return NotImplemented
        return _arrays_equal(self, other, GLOBAL_ARRAYS)


@dataclass(frozen=True)
class RunMeta:
    """What the run was: terrain, start date, label, why it stopped, message statistics."""

    terrain_id: str
    date: str  # ISO 8601 wall-clock start, UTC; also the file's top-level key
    run_id: str
    stop_reason: str
    message_counts: Mapping[str, int] = field(default_factory=dict)  # per topic, received
    message_drops: Mapping[str, int] = field(default_factory=dict)  # per topic/cause, dropped
    extra: Mapping[str, Any] = field(default_factory=dict)  # free JSON-able fields
    # The terrain the run walked on (format 2): png_sha256, width_px, height_px, resolution_m.
    # None: not known (format 1, or a recorder started without a terrain folder).
    terrain: Mapping[str, Any] | None = None


@dataclass(frozen=True, eq=False)
class Recording:
    """One run: metadata, footholds ordered by index, and the global body track."""

    meta: RunMeta
    footholds: tuple[Foothold, ...]
    global_track: GlobalTrack

    @property
    def key(self) -> str:
        """The file's top-level key: the recording date and time (thesis Figure 3.3)."""
        return self.meta.date

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Recording):
            return NotImplemented
        return (
            self.meta == other.meta
            and self.footholds == other.footholds
            and self.global_track == other.global_track
        )


def utc_now_iso() -> str:
    """Current wall-clock time as ISO 8601 UTC with milliseconds (the recording key)."""
    return datetime.now(UTC).isoformat(timespec='milliseconds')


def default_filename(meta: RunMeta) -> str:
    """A sortable, filesystem-safe file name for a run: <date>_<run_id>.json."""
    stamp = ''.join(c if c.isalnum() else '-' for c in meta.date)
    label = ''.join(c if c.isalnum() or c in '-_' else '-' for c in meta.run_id)
    return f'{stamp}_{label}.json'


def command_from_twist(linear_x_mps: float, linear_y_mps: float) -> tuple[float, float]:
    """Desired speed (m/s) and direction (rad, body frame) from a body-frame cmd_vel."""
    return math.hypot(linear_x_mps, linear_y_mps), math.atan2(linear_y_mps, linear_x_mps)


# --------------------------------------------------------------------------------------------
# Incremental builder, called once per state message by the recorder node.


# One foot in one state message (world frame, SI units, quaternion x, y, z, w): the decoded
# FootState itself, so the recorder feeds the decoder's output in unchanged.
FootSample = FootView


class _Rows:
    """A float64 (n, width) table filled a row at a time (array('d'): amortised O(1) appends).

    A row is given in parts (values, or raw little-endian doubles straight from a message),
    so the recorder never makes a Python float of what it only stores.
    """

    __slots__ = ('_data', '_width')

    def __init__(self, width: int) -> None:
        self._data = array('d')
        self._width = width

    def extend(self, values: Iterable[float]) -> None:
        """Append values (part of a row)."""
        self._data.extend(values)

    def append_row(self, row: tuple[float, ...]) -> None:
        """Append one whole row; ValueError (nothing appended) if its width is wrong."""
        if len(row) != self._width:
            raise ValueError(f'a row of {len(row)} values, expected {self._width}')
        self._data.extend(row)

    def append_value(self, value: float) -> None:
        """Append one value (part of a row)."""
        self._data.append(value)

    def extend_raw(self, doubles: bytes) -> None:
        """Append little-endian float64 bytes (part of a row), as a CDR message holds them."""
        if _LITTLE_ENDIAN:
            self._data.frombytes(doubles)
        else:
            part = array('d', doubles)
            part.byteswap()
            self._data.extend(part)

    def __len__(self) -> int:
        return len(self._data) // self._width

    def first_row(self) -> array:
        """The first row (empty before one is appended)."""
        return self._data[: self._width]

    def columns(self) -> np.ndarray:
        """A copy of the rows, (n, width)."""
        return np.array(self._data, dtype=np.float64).reshape(-1, self._width)


# Stance rows as stored: time, then the FootState vectors in message order (contact_position,
# foot_position, foot_orientation, contact_force, contact_torque), so the recorder appends
# them as the raw doubles of the message.
_LITTLE_ENDIAN = sys.byteorder == 'little'
_STANCE_WIDTH = 17
_CONTACT, _CENTRE, _ORIENTATION = slice(1, 4), slice(4, 7), slice(7, 11)
_FORCE, _TORQUE = slice(11, 14), slice(14, 17)
_GLOBAL_WIDTH = 16  # time, body 13 (position, quaternion, linear, angular), speed, direction


class _OpenStance:
    """A foothold between touchdown and lift-off."""

    __slots__ = ('index', 'foot_id', 'touchdown_observed', 'rows', 'start_s', 'targets')

    def __init__(self, index: int, foot_id: str, touchdown_observed: bool, start_s: float) -> None:
        self.index = index
        self.foot_id = foot_id
        self.touchdown_observed = touchdown_observed
        self.rows = _Rows(_STANCE_WIDTH)
        self.start_s = start_s
        self.targets: tuple[np.ndarray, np.ndarray] | None = None  # (nominal, commanded)

    def close(self, liftoff_observed: bool, dtype: type = STORED_DTYPE) -> Foothold:
        data = self.rows.columns()
        data[:, 1:] = rounded(data[:, 1:], dtype)  # the stamps (column 0) stay float64
        centre = data[:, _CENTRE]
        # States without a ball centre (version-1 bags) give NaN rows: the field is absent.
        centre = None if np.isnan(centre).all() and centre.shape[0] else centre
        return Foothold(
            self.index,
            self.foot_id,
            data[:, 0],
            data[:, _CONTACT],
            data[:, _ORIENTATION],
            data[:, _FORCE],
            data[:, _TORQUE],
            self.touchdown_observed,
            liftoff_observed,
            centre,
            *(self.targets or (None, None)),
        )


class RunRecorder:
    """Builds a Recording from state samples; opens a foothold at touchdown, closes at lift-off.

    Touchdown and lift-off are the stance's (foothold_msgs_py.stance.StanceTracker): contact
    flicker within a stance neither closes it nor opens a new one; the samples of a flicker
    gap carry no contact and are not stored. `stance_min_air_s` = 0 cuts a foothold at every
    contact change (the segmentation of recording formats 1 and 2).

    `add_raw_sample` costs a few microseconds (raw doubles appended to array('d')) so the
    recorder node can call it once per message.
    """

    def __init__(
        self,
        terrain_id: str,
        run_id: str,
        date: str | None = None,
        terrain: Mapping[str, Any] | None = None,
        stance_min_air_s: float = STANCE_MIN_AIR_S,
        dtype: type = STORED_DTYPE,
    ) -> None:
        self.terrain_id = terrain_id
        self.dtype = dtype  # the physics values' precision (np.float64: as the messages had)
        self.terrain = dict(terrain) if terrain is not None else None
        self.run_id = run_id
        self.date = date if date is not None else utc_now_iso()
        self._global = _Rows(_GLOBAL_WIDTH)
        self._open: dict[str, _OpenStance] = {}
        self._tracker = StanceTracker(stance_min_air_s)
        # foot -> (swing start s, nominal, commanded) for the foot's next touchdown
        self._targets: dict[str, tuple[float, np.ndarray, np.ndarray]] = {}
        self._closed: list[Foothold] = []
        self._next_index = 0
        self._last_time_s = -math.inf
        self._counts: dict[str, int] = {}
        self._drops: dict[str, int] = {}
        self._result: Recording | None = None

    @property
    def n_samples(self) -> int:
        """Samples recorded so far."""
        return len(self._global)

    @property
    def footholds_started(self) -> int:
        """Footholds opened so far (including the ones still in stance)."""
        return self._next_index

    @property
    def footholds_completed(self) -> int:
        """Footholds closed by a lift-off so far."""
        return len(self._closed)

    def open_stances(self) -> dict[str, tuple[int, tuple[float, ...]]]:
        """{foot_id: (foothold index, contact point at touchdown)} of the stances open now."""
        return {
            foot_id: (s.index, tuple(s.rows.first_row()[_CONTACT]))
            for foot_id, s in self._open.items()
        }

    def completed_since(self, start: int) -> list[Foothold]:
        """The footholds closed by a lift-off, from the `start`-th on (lift-off order)."""
        return self._closed[start:]

    def count_message(self, topic: str, n: int = 1) -> None:
        """Count received messages of a topic (stored in meta.message_counts)."""
        self._counts[topic] = self._counts.get(topic, 0) + n

    def count_drop(self, reason: str, n: int = 1) -> None:
        """Count messages that were lost or refused (stored in meta.message_drops)."""
        self._drops[reason] = self._drops.get(reason, 0) + n

    def add_sample(
        self,
        time_s: float,
        body_position: Sequence[float],
        body_quaternion: Sequence[float],
        twist_linear: Sequence[float],
        twist_angular: Sequence[float],
        desired_speed_mps: float,
        desired_direction_rad: float,
        feet: Iterable[FootSample],
    ) -> None:
        """Record one state sample; samples not later than the previous one are dropped."""
        if not self._take_time(time_s):
            return
        self._global.append_row(
            (
                time_s,
                *body_position,
                *body_quaternion,
                *twist_linear,
                *twist_angular,
                desired_speed_mps,
                desired_direction_rad,
            )
        )
        first = len(self._global) == 1
        for foot in feet:
            stance = self._stance(foot.foot_id, foot.in_contact, first, time_s)
            if stance is not None:
                stance.rows.append_row(
                    (
                        time_s,
                        *foot.contact_position,
                        *foot.foot_position,
                        *foot.foot_orientation,
                        *foot.contact_force,
                        *foot.contact_torque,
                    )
                )

    def add_raw_sample(
        self,
        time_s: float,
        body: bytes,
        command: tuple[float, float],
        feet: Iterable[tuple[str, bool, bytes]],
    ) -> None:
        """add_sample with the message's raw float64 bytes: the 13 body doubles (position,
        quaternion, linear, angular twist) and, per foot, (foot_id, in_contact, its 16 FootState
        doubles in message order; read only when in contact)."""
        if not self._take_time(time_s):
            return
        rows = self._global
        rows.append_value(time_s)
        rows.extend_raw(body)
        rows.extend(command)
        first = len(rows) == 1
        for foot_id, in_contact, vectors in feet:
            stance = self._stance(foot_id, in_contact, first, time_s)
            if stance is not None:
                stance.rows.append_value(time_s)
                stance.rows.extend_raw(vectors)

    def _take_time(self, time_s: float) -> bool:
        """False (and counted) for a sample not later than the one before."""
        if self._result is not None:
            raise RecorderStateError(
                f'run {self.run_id!r} is finished; start a new RunRecorder for a new run'
            )
        if not time_s > self._last_time_s:
            self.count_drop('non_monotonic_time')
            return False
        self._last_time_s = time_s
        return True

    def _stance(
        self, foot_id: str, in_contact: bool, first: bool, time_s: float
    ) -> _OpenStance | None:
        """The foot's open stance to append this sample to, or None (in the air, or in a
        contact gap too short to end the stance: foothold_msgs_py.stance)."""
        event = self._tracker.step(foot_id, time_s, in_contact)
        if event is CONTINUE:
            return self._open[foot_id]
        if event is OPEN:
            if foot_id not in FOOT_IDS:
                raise ValueError(f'foot_id {foot_id!r} is not one of {FOOT_IDS}')
            stance = _OpenStance(self._next_index, foot_id, not first, time_s)
            pending = self._targets.pop(foot_id, None)
            if pending is not None and pending[0] < time_s:
                stance.targets = pending[1:]
            self._next_index += 1
            self._open[foot_id] = stance
            return stance
        if event is CLOSE:
            self._closed.append(self._open.pop(foot_id).close(True, self.dtype))
        return None

    def add_swing_target(
        self,
        foot_id: str,
        time_s: float,
        nominal: Sequence[float],
        commanded: Sequence[float],
    ) -> None:
        """The swing of `foot_id` that started at `time_s` was sent to `commanded` (the crawl's
        own foothold: `nominal`); both go to the foot's first stance after `time_s`."""
        if foot_id not in FOOT_IDS:
            raise ValueError(f'foot_id {foot_id!r} is not one of {FOOT_IDS}')
        targets = np.array(nominal, dtype=np.float64), np.array(commanded, dtype=np.float64)
        stance = self._open.get(foot_id)
        if stance is not None and stance.start_s > time_s:  # the touchdown came first
            stance.targets = targets
        else:
            self._targets[foot_id] = (time_s, *targets)

    def finish(self, stop_reason: str, extra: Mapping[str, Any] | None = None) -> Recording:
        """Close open stances (lift-off not observed) and return the Recording; idempotent."""
        if self._result is not None:
            return self._result
        # An open stance in a contact gap at the end: its lift-off is not confirmed either.
        footholds = self._closed + [s.close(False, self.dtype) for s in self._open.values()]
        footholds.sort(key=lambda f: f.index)
        data = self._global.columns()
        data[:, 1:] = rounded(data[:, 1:], self.dtype)
        track = GlobalTrack(
            data[:, 0],
            data[:, 1:4],
            data[:, 4:8],
            data[:, 8:11],
            data[:, 11:14],
            data[:, 14],
            data[:, 15],
        )
        meta = RunMeta(
            self.terrain_id,
            self.date,
            self.run_id,
            stop_reason,
            dict(self._counts),
            dict(self._drops),
            dict(extra or {}),
            self.terrain,
        )
        self._result = Recording(meta, tuple(footholds), track)
        self._open.clear()
        self._closed = []
        return self._result


# --------------------------------------------------------------------------------------------
# Writer: streams the JSON to a temporary file and publishes it atomically.


def _meta_to_json(meta: RunMeta) -> dict[str, Any]:
    return {
        'format': FORMAT_NAME,
        'format_version': FORMAT_VERSION,
        'terrain_id': meta.terrain_id,
        'date': meta.date,
        'run_id': meta.run_id,
        'stop_reason': meta.stop_reason,
        'message_counts': dict(meta.message_counts),
        'message_drops': dict(meta.message_drops),
        'extra': dict(meta.extra),
        **({'terrain': dict(meta.terrain)} if meta.terrain is not None else {}),
    }


def _foothold_to_json(foothold: Foothold) -> dict[str, Any]:
    out: dict[str, Any] = {'foot_id': foothold.foot_id}
    out.update(
        {name: encode_ndarray(compact(getattr(foothold, name))) for name in FOOTHOLD_ARRAYS}
    )
    if foothold.foot_centre is not None:
        out[FOOT_CENTRE] = encode_ndarray(compact(foothold.foot_centre))
    for name in FOOTHOLD_TARGETS:
        if getattr(foothold, name) is not None:
            out[name] = encode_ndarray(getattr(foothold, name))
    out['touchdown_observed'] = foothold.touchdown_observed
    out['liftoff_observed'] = foothold.liftoff_observed
    return out


class RecordingWriter:
    """Writes one Recording to `path`; the file appears under its name only when complete.

    A path ending in `.gz` (the recorder's `<run_id>.json.gz`) gets the JSON gzip-compressed.
    Use as a context manager (`with RecordingWriter(p) as w: w.write(rec)`): a normal exit
    publishes the file (finish), an exception discards the temporary file (abort).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._atomic: AtomicFile | None = None
        self._file: Any = None
        self._compress = self.path.name.endswith(GZIP_SUFFIX)
        self._written = False
        self._finished = False

    def open(self) -> RecordingWriter:
        """Create the temporary file next to the target; refuse if the target exists."""
        if self._file is not None or self._finished:
            raise RecorderStateError(f'writer for {self.path} is already open or finished')
        if self.path.exists():
            raise RecordingExistsError(
                f'{self.path} already exists; recordings are never overwritten, '
                'choose another file name (e.g. default_filename(meta))'
            )
        try:
            self._atomic = AtomicFile(self.path, binary=self._compress)
        except FinalNameTakenError as err:
            raise RecordingExistsError(
                f'{self.path} already exists; recordings are never overwritten, '
                'choose another file name (e.g. default_filename(meta))'
            ) from err
        self._file = self._atomic.file
        if self._compress:
            # No name and no time in the gzip header: the same run gives the same bytes.
            packed = gzip.GzipFile('', 'wb', GZIP_LEVEL, self._atomic.file, mtime=0)
            self._file = io.TextIOWrapper(packed, encoding='utf-8')
        return self

    def write(self, recording: Recording) -> None:
        """Serialise the recording, one foothold at a time (no whole-file string in memory)."""
        if self._file is None:
            self.open()
        if self._written:
            raise RecorderStateError(f'{self.path}: a recording file holds exactly one run')
        out = self._file
        out.write('{' + json.dumps(recording.key) + ': {"meta": ')
        out.write(json.dumps(_meta_to_json(recording.meta)))
        out.write(', "footholds": {')
        for i, foothold in enumerate(recording.footholds):
            sep = ', ' if i else ''
            out.write(f'{sep}"{foothold.index}": ' + json.dumps(_foothold_to_json(foothold)))
        track = recording.global_track
        out.write('}, "global": ')
        out.write(
            json.dumps({n: encode_ndarray(compact(getattr(track, n))) for n in GLOBAL_ARRAYS})
        )
        out.write('}}\n')
        self._written = True

    def finish(self) -> Path:
        """Flush, fsync and rename to the final name; idempotent. Returns the final path."""
        if self._finished:
            return self.path
        if not self._written:
            raise RecorderStateError(f'{self.path}: nothing written; call write() or abort()')
        if self._compress:
            try:
                self._file.close()  # the gzip trailer; the temporary file stays open
            except BaseException:
                self.abort()
                raise
        self._file = None
        try:
            self._atomic.commit()  # removes the temporary if publishing fails
        except FinalNameTakenError as err:
            raise RecordingExistsError(
                f'{self.path} appeared while writing; recordings are never overwritten'
            ) from err
        self._finished = True
        return self.path

    close = finish

    def abort(self) -> None:
        """Discard the temporary file; nothing appears under the final name. Idempotent."""
        if self._compress and self._file is not None:
            with contextlib.suppress(OSError, ValueError):  # a full disk: the file goes anyway
                self._file.close()
        self._file = None
        if self._atomic is not None and not self._finished:
            self._atomic.abort()
            self._atomic = None

    def __enter__(self) -> RecordingWriter:
        return self if self._file is not None else self.open()

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.finish()
        else:
            self.abort()


def write_recording(path: str | os.PathLike[str], recording: Recording) -> Path:
    """Write one recording atomically to a new file and return its path."""
    with RecordingWriter(path) as writer:
        writer.write(recording)
    return writer.path


# --------------------------------------------------------------------------------------------
# Reader: parses and validates; every problem becomes a RecordingFormatError.


def _field(mapping: Mapping[str, Any], name: str, kind: type, where: str) -> Any:
    """Return mapping[name] if present and of type kind (bools are not ints here)."""
    if name not in mapping:
        raise RecordingFormatError(f'{where}: missing field "{name}"')
    value = mapping[name]
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise RecordingFormatError(
            f'{where}.{name}: expected {kind.__name__}, got {type(value).__name__}'
        )
    return value


def _int_map(value: Any, where: str) -> dict[str, int]:
    if not isinstance(value, dict) or not all(
        isinstance(v, int) and not isinstance(v, bool) for v in value.values()
    ):
        raise RecordingFormatError(f'{where}: expected an object of integer counts')
    return dict(value)


def _parse_meta(meta: Any, where: str) -> RunMeta:
    if not isinstance(meta, dict):
        raise RecordingFormatError(f'{where}: expected an object')
    if meta.get('format') != FORMAT_NAME:
        raise RecordingFormatError(
            f'{where}.format is {meta.get("format")!r}, expected {FORMAT_NAME!r}: '
            'not a foothold recording'
        )
    version = meta.get('format_version')
    if not isinstance(version, int) or isinstance(version, bool):
        raise RecordingFormatError(
            f'{where}.format_version is {version!r}, not an integer: the file was not written '
            'by foothold_recorder (or was edited); re-record the run or restore the file'
        )
    if version not in READABLE_VERSIONS:
        raise RecordingFormatError(
            f'{where}.format_version is {version!r}; this reader reads versions '
            f'{", ".join(map(str, READABLE_VERSIONS))}: update foothold_recorder to read '
            'newer files'
        )
    extra = _field(meta, 'extra', dict, where)
    terrain = _field(meta, 'terrain', dict, where) if 'terrain' in meta else None
    return RunMeta(
        terrain_id=_field(meta, 'terrain_id', str, where),
        date=_field(meta, 'date', str, where),
        run_id=_field(meta, 'run_id', str, where),
        stop_reason=_field(meta, 'stop_reason', str, where),
        message_counts=_int_map(meta.get('message_counts'), f'{where}.message_counts'),
        message_drops=_int_map(meta.get('message_drops'), f'{where}.message_drops'),
        extra=extra,
        terrain=terrain,
    )


def _parse_foothold(key: str, value: Any, where: str) -> Foothold:
    where = f'{where}["{key}"]'
    if not key.isdigit() or not isinstance(value, dict):
        raise RecordingFormatError(f'{where}: keys must be decimal indices, values objects')
    arrays = {name: decode_ndarray(value.get(name), f'{where}.{name}') for name in FOOTHOLD_ARRAYS}
    centre = (
        decode_ndarray(value[FOOT_CENTRE], f'{where}.{FOOT_CENTRE}')
        if FOOT_CENTRE in value
        else None
    )
    targets = {
        name: decode_ndarray(value[name], f'{where}.{name}') if name in value else None
        for name in FOOTHOLD_TARGETS
    }
    try:
        return Foothold(
            index=int(key),
            foot_id=_field(value, 'foot_id', str, where),
            **arrays,
            touchdown_observed=_field(value, 'touchdown_observed', bool, where),
            liftoff_observed=_field(value, 'liftoff_observed', bool, where),
            foot_centre=centre,
            **targets,
        )
    except RecordingFormatError as err:
        raise RecordingFormatError(f'{where}: {err}') from err


def parse_recording(document: Any, source: str = '<recording>') -> Recording:
    """Validate a decoded JSON document and build the Recording."""
    if not isinstance(document, dict) or len(document) != 1:
        raise RecordingFormatError(
            f'{source}: expected one top-level key (the recording date), '
            f'got {len(document) if isinstance(document, dict) else type(document).__name__}'
        )
    ((key, body),) = document.items()
    if not isinstance(body, dict):
        raise RecordingFormatError(f'{source}: the value of "{key}" must be an object')
    meta = _parse_meta(body.get('meta'), f'{source}: meta')
    if meta.date != key:
        raise RecordingFormatError(f'{source}: top-level key {key!r} != meta.date {meta.date!r}')
    raw_footholds = _field(body, 'footholds', dict, source)
    footholds = [_parse_foothold(k, v, f'{source}: footholds') for k, v in raw_footholds.items()]
    footholds.sort(key=lambda f: f.index)
    raw_global = _field(body, 'global', dict, source)
    arrays = {n: decode_ndarray(raw_global.get(n), f'{source}: global.{n}') for n in GLOBAL_ARRAYS}
    try:
        track = GlobalTrack(**arrays)
    except RecordingFormatError as err:
        raise RecordingFormatError(f'{source}: {err}') from err
    return Recording(meta, tuple(footholds), track)


def _unpacked(data: bytes, path: Path) -> bytes:
    """The JSON bytes of a recording file: gzip data decompressed, plain JSON as it is."""
    if data[: len(_GZIP_MAGIC)] != _GZIP_MAGIC:
        return data
    try:
        return gzip.decompress(data)
    except (OSError, EOFError, zlib.error) as err:
        raise RecordingFormatError(
            f'{path}: not a whole gzip file ({err}); the file is truncated or corrupt, '
            'record the run again or drop the file'
        ) from err


def read_recording(path: str | os.PathLike[str]) -> Recording:
    """Read and validate a recording file (.json or .json.gz); RecordingFormatError if bad."""
    path = Path(path)
    try:
        text = _unpacked(path.read_bytes(), path)
        document = json.loads(text)
    except json.JSONDecodeError as err:
        raise RecordingFormatError(
            f'{path}: not valid JSON ({err.msg} at byte {err.pos} of {len(text)}); the file is '
            'truncated or corrupt, record the run again or drop the file'
        ) from err
    except UnicodeDecodeError as err:
        raise RecordingFormatError(f'{path}: not UTF-8 text ({err}); corrupt file') from err
    try:
        return parse_recording(document, str(path))
    except RecordingFormatError:
        raise
    except (TypeError, ValueError, AttributeError) as err:
        raise RecordingFormatError(f'{path}: wrong schema ({err})') from err
