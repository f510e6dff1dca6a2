"""The recorder's logic without ROS: one run at a time, raw messages in, JSON + MCAP out."""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import NamedTuple, NoReturn

from foothold_msgs_py.disk_full import is_disk_full
from foothold_msgs_py.input_checks import non_finite
from foothold_msgs_py.quadruped_state_cdr import StateDecodeError, StateView
from foothold_msgs_py.run_files import RUN_SUFFIXES, bag_path, recording_path
from foothold_msgs_py.state_fields import BODY_DOUBLES, FOOT_DOUBLES, FieldReader, StateOffsets
from foothold_msgs_py.twist_cdr import decode_twist
from foothold_recorder.bag import BagWriter
from foothold_recorder.errors import (
    DiskFullError,
    OutputDirError,
    RecorderBehind,
    RequestRefused,
)
from foothold_recorder.recorder_viewer import RecorderViewer
from foothold_recorder.recording import (
    FOOT_IDS,
    RecordingWriter,
    RunRecorder,
    command_from_twist,
    utc_now_iso,
)
from foothold_recorder.run_tail import RUN_END_TAIL_S, RunTail
from foothold_recorder.terrain_binding import binding_to_metadata, terrain_binding
from foothold_recorder.topic_names import (
    CMD_VEL_TOPIC,
    RECORDED_TOPICS,
    STATE_TOPIC,
    SWING_TARGET_TOPIC,
)
from foothold_recorder.viewer_topics import BAG_TF_PERIOD_S, ViewerConfig

STATUS_OK = 0  # foothold_msgs/QuadrupedState.STATUS_OK (a ROS test checks they agree)
# Names of the MCAP metadata records that make a bag self-describing (see bag_recording.py).
RUN_METADATA = 'foothold_run'
RUN_END_METADATA = 'foothold_run_end'
# A label that can name files (numbered campaign runs: 'r000042').
FILE_SAFE_LABEL = re.compile(r'[A-Za-z0-9][A-Za-z0-9_-]*')
# A state stamped this close to a requested end counts as the end (float round-off only).
END_TOLERANCE_NS = 50_000


@dataclass(frozen=True)
class RecorderConfig:
    """Where runs go, and which terrains exist (None: accept any non-empty terrain id)."""

    output_dir: Path | str
    terrain_dir: Path | str | None = None
    # Numbered campaigns: name a run run_<label>_<terrain> (the same in every repetition), and
    # on shutdown drop the run in progress instead of writing it cut short (it is run again).
    reproducible: bool = False
    end_tail_s: float = RUN_END_TAIL_S  # sim time held back for a stop that names its end
    viewer_topics: bool = True  # /tf, /footholds, ... in every bag (docs/viewer.md)
    # The state stream in the bag too (then the bag alone replays and rebuilds the run; about
    # 55 kB more per foothold). Off: the JSON is the run's one full copy of the states.
    bag_states: bool = False


@dataclass(frozen=True)
class RunResult:
    """What a finished run wrote."""

    run_id: str
    footholds: int
    dropped: int
    reason: str
    paths: tuple[Path, ...] = field(default_factory=tuple)


class _ActiveRun:
    """Everything of the run in progress."""

    def __init__(
        self,
        run_id: str,
        terrain_id: str,
        label: str,
        bag: BagWriter,
        terrain: dict | None,
        start_ns: int,
        tail_s: float,
        bag_states: bool,
    ) -> None:
        self.run_id = run_id
        self.bag_states = bag_states
        self.label = label
        self.recorder = RunRecorder(terrain_id, run_id, date=utc_now_iso(), terrain=terrain)
        self.bag = bag
        self.dropped = 0
        self.start_ns = start_ns  # states stamped up to this belong to the run before
        self.tail: RunTail[tuple] = RunTail(self._commit, tail_s)
        self.viewer = None  # the run's ViewerScene, if viewer topics are on

    def _commit(self, item: tuple) -> None:
        """Write one held-back message for good: bag, then (for a state) the recording; a
        swing target goes to the recording only (in the order it came among the states)."""
        topic, data, stamp_ns, msg, command = item
        if topic == SWING_TARGET_TOPIC:
            self.recorder.count_message(topic)
            self.recorder.add_swing_target(*msg)
            return
        if topic != STATE_TOPIC or self.bag_states:
            self.bag.write(topic, data, stamp_ns)
        self.recorder.count_message(topic)
        if msg is not None:
            add_raw_state(self.recorder, msg, command)
            if self.viewer is not None and msg.status == STATUS_OK:
                self.viewer.on_state(data, stamp_ns, self.recorder)


class RecorderSession:
    """Serves start/stop and records state messages of the active run."""

    def __init__(self, config: RecorderConfig) -> None:
        self.config = config
        self.output_dir = Path(config.output_dir)
        try:
            self.output_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputDirError(
                f'cannot create output_dir {self.output_dir}: {err}. Choose a writable directory.'
            ) from err
        if not os.access(self.output_dir, os.W_OK):
            raise OutputDirError(f'output_dir {self.output_dir} is not writable.')
        self._run: _ActiveRun | None = None
        self._last_sequence: int | None = None
        self._command = (0.0, 0.0)
        self.viewer = (
            RecorderViewer(ViewerConfig(tf_period_s=BAG_TF_PERIOD_S, float32_values=True))
            if config.viewer_topics
            else None
        )

    @property
    def recording(self) -> bool:
        """Whether a run is in progress."""
        return self._run is not None

    def start(self, terrain_id: str, run_label: str = '', start_stamp_s: float = 0.0) -> str:
        """Open a new run on `terrain_id`; returns its id. Refuses while recording.

        States stamped up to `start_stamp_s` (sim time) are left out: they belong to the run
        before, and a recorder behind the simulator may still be receiving them.
        """
        if self._run is not None:
            raise RequestRefused(
                f'already recording {self._run.run_id}; call stop_recording '
                'first (nothing was changed)'
            )
        self._check_terrain(terrain_id)
        terrain_dir = self.config.terrain_dir
        binding = terrain_binding(terrain_dir, terrain_id) if terrain_dir is not None else None
        run_id = self._new_run_id(terrain_id, run_label)
        topics = {
            name: topic
            for name, topic in RECORDED_TOPICS.items()
            if name != STATE_TOPIC or self.config.bag_states
        }
        bag = BagWriter(bag_path(self.output_dir, run_id), topics)
        try:
            bag.open()
        except OSError as err:
            bag.abort()
            if is_disk_full(err):
                raise self._disk_full(run_id, err) from err
            raise
        self._last_sequence = None  # gaps count from the run's first state
        self._run = _ActiveRun(
            run_id,
            terrain_id,
            run_label,
            bag,
            binding,
            int(round(start_stamp_s * 1e9)),
            self.config.end_tail_s,
            self.config.bag_states,
        )
        if self.viewer is not None:
            self._run.viewer = self.viewer.scene(bag, terrain_dir, terrain_id, binding)
        bag.add_metadata(
            RUN_METADATA,
            {
                'run_id': run_id,
                'terrain_id': terrain_id,
                'date': self._run.recorder.date,
                'run_label': run_label,
                **binding_to_metadata(binding),
            },
        )
        return run_id

    def stop(self, reason: str, end_stamp_s: float = 0.0) -> RunResult:
        """Finish the run in progress: write its JSON and close its bag under final names.

        `end_stamp_s` > 0 ends the run at that sim time: later states are left out. Raises
        RecorderBehind (nothing changed) while the state at that time has not arrived yet.
        """
        run = self._run
        if run is None:
            raise RequestRefused('not recording; call start_recording first (nothing was changed)')
        end_ns = int(round(end_stamp_s * 1e9)) + END_TOLERANCE_NS if end_stamp_s > 0 else None
        newest_ns = run.tail.newest_ns
        if end_ns is not None and (newest_ns is None or newest_ns + 2 * END_TOLERANCE_NS < end_ns):
            raise RecorderBehind(
                f'the state at t={end_stamp_s:.3f} s has not arrived yet; call '
                'stop_recording again (nothing was changed)'
            )
        if (
            end_ns is not None
            and run.tail.committed_ns is not None
            and run.tail.committed_ns > end_ns
        ):
            run.recorder.count_drop('written_before_end_was_known')
        self._run = None
        json_path = recording_path(self.output_dir, run.run_id)
        try:
            after_end = run.tail.flush(end_ns)
            extra = {
                'run_label': run.label,
                'bag': bag_path(self.output_dir, run.run_id).name,
                'messages_dropped': run.dropped,
                'messages_after_end': after_end,
            }
            recording = run.recorder.finish(reason, extra=extra)
            with RecordingWriter(json_path) as writer:
                writer.write(recording)
            run.bag.add_metadata(RUN_END_METADATA, {'stop_reason': reason})
            bag_file = run.bag.finish()
        except OSError as err:
            if not is_disk_full(err):
                raise
            json_path.unlink(missing_ok=True)  # published just now, its bag could not be
            self._discard(run, err)
        return RunResult(
            run.run_id, len(recording.footholds), run.dropped, reason, (json_path, bag_file)
        )

    def close_if_recording(self, reason: str) -> RunResult | None:
        """Finish the run in progress, if any (used on shutdown); reproducible: drop it."""
        if self._run is None:
            return None
        if self.config.reproducible:
            run, self._run = self._run, None
            run.bag.abort()
            return RunResult(run.run_id, 0, run.dropped, f'{reason} (discarded)')
        return self.stop(reason)

    def on_state(self, data: bytes) -> None:
        """Record one serialized QuadrupedState of the simulator."""
        run = self._run
        if run is None:
            return  # between runs nothing is kept, so nothing is decoded
        try:
            msg = read_recorded_state(data)  # no floats made: raw doubles go to the recording
        except StateDecodeError:
            run.recorder.count_drop('undecodable_state')
            return
        stamp_ns = msg.stamp_ns
        if stamp_ns <= run.start_ns:
            return  # a late state of the run before
        gap = self._sequence_gap(msg.sequence)
        if gap:
            run.dropped += gap
            run.recorder.count_drop('sequence_gap', gap)
        try:
            run.tail.add(stamp_ns, (STATE_TOPIC, data, stamp_ns, msg, self._command))
        except OSError as err:  # the bag writes a chunk now and then
            if not is_disk_full(err):
                raise
            self._discard(run, err)

    def on_cmd_vel(self, data: bytes) -> None:
        """Keep the commanded speed and direction; bag it at the latest state stamp."""
        twist = decode_twist(data)
        if non_finite(x=twist.linear_x, y=twist.linear_y) is not None:
            if self._run is not None:  # only finite commands are kept
                self._run.recorder.count_drop('cmd_vel_not_finite')
            return
        self._command = command_from_twist(twist.linear_x, twist.linear_y)
        run = self._run
        if run is not None:
            # Logged at the run's latest state (sim time), so the bag stays in stamp order.
            log_ns = run.tail.newest_ns if run.tail.newest_ns is not None else run.start_ns
            try:
                run.tail.add(log_ns, (CMD_VEL_TOPIC, data, log_ns, None, None))
            except OSError as err:
                if not is_disk_full(err):
                    raise
                self._discard(run, err)

    def _discard(self, run: _ActiveRun, err: OSError) -> NoReturn:
        """The disk is full: drop the run in progress (its hidden bag too), raise DiskFullError."""
        self._run = None
        run.bag.abort()
        raise self._disk_full(run.run_id, err) from err

    def _disk_full(self, run_id: str, err: OSError) -> DiskFullError:
        return DiskFullError(
            f'no space left on the device of {self.output_dir} ({err.strerror or err}): run'
            f' {run_id} was discarded, nothing of it is kept; free space, then start again'
        )

    def on_swing_target(
        self,
        foot_id: str,
        stamp_s: float,
        nominal: tuple[float, float, float],
        commanded: tuple[float, float, float],
    ) -> None:
        """Give a swing's nominal and commanded foothold to the foot's next foothold."""
        run = self._run
        if run is None:
            return
        values = (stamp_s, *nominal, *commanded)
        if foot_id not in FOOT_IDS or not all(math.isfinite(v) for v in values):
            run.recorder.count_drop('swing_target_invalid')
            return
        stamp_ns = round(stamp_s * 1e9)
        if stamp_ns <= run.start_ns:
            return  # a swing of the run before
        # Through the tail, like the states: it reaches the recording in arrival order.
        target = (foot_id, stamp_s, nominal, commanded)
        run.tail.add(stamp_ns, (SWING_TARGET_TOPIC, None, stamp_ns, target, None))

    def on_robot_description(self, data: bytes) -> str | None:
        """Keep the simulator's URDF (serialized std_msgs/String) for /tf and the bags."""
        if self.viewer is None:
            return None
        problem = self.viewer.on_robot_description(data)
        if problem is None and self._run is not None and self._run.viewer is not None:
            self.viewer.update(self._run.viewer)
        return problem

    def on_scores(self, data: bytes) -> None:
        """Keep the scorer's latest OccupancyGrid (serialized) for the run's bag."""
        run = self._run
        if run is not None and run.viewer is not None:
            run.viewer.set_scores(data)

    def _sequence_gap(self, sequence: int) -> int:
        last, self._last_sequence = self._last_sequence, sequence
        if last is None or sequence <= last:
            return 0  # first message, or the simulator restarted its count
        return sequence - last - 1

    def _check_terrain(self, terrain_id: str) -> None:
        if not terrain_id or '/' in terrain_id or terrain_id.startswith('.'):
            raise RequestRefused(
                f'terrain_id {terrain_id!r} is not a terrain identifier; '
                'pass the terrain file stem, e.g. terrain_000'
            )
        terrain_dir = self.config.terrain_dir
        if terrain_dir is not None and not (Path(terrain_dir) / f'{terrain_id}.png').is_file():
            raise RequestRefused(
                f'unknown terrain_id {terrain_id!r}: no {terrain_id}.png in {terrain_dir}'
            )

    def _new_run_id(self, terrain_id: str, run_label: str) -> str:
        if self.config.reproducible and FILE_SAFE_LABEL.fullmatch(run_label):
            base = f'run_{run_label}_{terrain_id}'
        else:
            stamp = datetime.now(UTC).strftime('%Y%m%dT%H%M%S%f')[:-3]
            base = f'run_{stamp}_{terrain_id}'
        run_id, n = base, 1
        while any((self.output_dir / f'{run_id}{suffix}').exists() for suffix in RUN_SUFFIXES):
            run_id, n = f'{base}_{n}', n + 1
        return run_id


def add_state(recorder: RunRecorder, msg: StateView, command: tuple[float, float]) -> None:
    """Add one decoded state message to a run; states flagged unhealthy are counted."""
    if msg.status != STATUS_OK:
        recorder.count_drop('unhealthy_state')
        return
    recorder.add_sample(
        msg.stamp_s,
        msg.position,
        msg.orientation,
        msg.linear_velocity,
        msg.angular_velocity,
        *command,
        msg.feet,
    )


def _recorded_fields(offsets: StateOffsets) -> list[tuple[int, str]]:
    contacts = [(offset, '?') for offset in offsets.feet_in_contact]
    return [(offsets.stamp, 'iI'), (offsets.sequence, 'QB'), *contacts]


_RECORDED = FieldReader(_recorded_fields)
_BODY_BYTES = 8 * BODY_DOUBLES
_FOOT_BYTES = 8 * FOOT_DOUBLES


class RecordedState(NamedTuple):
    """One state as the recorder keeps it: stamp, sequence, status and the raw doubles."""

    stamp_ns: int
    stamp_s: float  # the same float as StateView.stamp_s
    sequence: int
    status: int
    body: bytes  # BODY_DOUBLES little-endian float64
    feet: tuple[tuple[str, bool, bytes], ...]  # foot_id, in_contact, FOOT_DOUBLES float64


def read_recorded_state(data: bytes) -> RecordedState:
    """The recorded fields of serialized QuadrupedState `data`; StateDecodeError if corrupt."""
    offsets, values = _RECORDED.read_with_offsets(data)
    sec, nanosec, sequence, status = values[:4]
    body = offsets.body
    feet = tuple(
        (foot_id, in_contact, data[at : at + _FOOT_BYTES] if in_contact else b'')
        for foot_id, in_contact, at in zip(offsets.foot_ids, values[4:], offsets.feet_vectors)
    )
    return RecordedState(
        sec * 1_000_000_000 + nanosec,
        sec + nanosec * 1e-9,
        sequence,
        status,
        data[body : body + _BODY_BYTES],
        feet,
    )


def add_raw_state(recorder: RunRecorder, msg: RecordedState, command: tuple[float, float]) -> None:
    """add_state for a state read by read_recorded_state (the live recorder's path)."""
    if msg.status != STATUS_OK:
        recorder.count_drop('unhealthy_state')
        return
    recorder.add_raw_sample(msg.stamp_s, msg.body, command, msg.feet)
