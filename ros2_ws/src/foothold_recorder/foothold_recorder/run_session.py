"""The recorder's logic without ROS: one run at a time, raw messages in, JSON + MCAP out."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from rclpy.serialization import deserialize_message

from foothold_msgs_py.input_checks import non_finite
from foothold_msgs_py.quadruped_state_cdr import (
    StateDecodeError,
    StateView,
    decode_quadruped_state,
)
from foothold_recorder.bag import BagWriter
from foothold_recorder.errors import RequestRefused
from foothold_recorder.recording import (
    RecordingWriter,
    RunRecorder,
    command_from_twist,
    utc_now_iso,
)
from foothold_recorder.terrain_binding import binding_to_metadata, terrain_binding
from foothold_recorder.topics import (
    CMD_VEL_TOPIC,
    RECORDED_TOPICS,
    STATE_TOPIC,
    QuadrupedState,
    Twist,
)

STATUS_OK = QuadrupedState.STATUS_OK
# Names of the MCAP metadata records that make a bag self-describing (see bag_recording.py).
RUN_METADATA = 'foothold_run'
RUN_END_METADATA = 'foothold_run_end'


@dataclass(frozen=True)
class RecorderConfig:
    """Where runs go, and which terrains exist (None: accept any non-empty terrain id)."""

    output_dir: Path | str
    terrain_dir: Path | str | None = None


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

    def __init__(self, run_id: str, terrain_id: str, label: str, bag: BagWriter,
                 terrain: dict | None) -> None:
        self.run_id = run_id
        self.label = label
        self.recorder = RunRecorder(terrain_id, run_id, date=utc_now_iso(), terrain=terrain)
        self.bag = bag
        self.dropped = 0


class RecorderSession:
    """Serves start/stop and records state messages of the active run."""

    def __init__(self, config: RecorderConfig) -> None:
        self.config = config
        self.output_dir = Path(config.output_dir)
        try:
            self.output_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise SystemExit(f'recorder: cannot create output_dir {self.output_dir}: {err}. '
                             'Choose a writable directory.') from err
        if not os.access(self.output_dir, os.W_OK):
            raise SystemExit(f'recorder: output_dir {self.output_dir} is not writable.')
        self._run: _ActiveRun | None = None
        self._last_sequence: int | None = None
        self._last_stamp_ns = 0
        self._command = (0.0, 0.0)

    @property
    def recording(self) -> bool:
        """Whether a run is in progress."""
        return self._run is not None

    def start(self, terrain_id: str, run_label: str = '') -> str:
        """Open a new run on `terrain_id`; returns its id. Refuses while recording."""
        if self._run is not None:
            raise RequestRefused(f'already recording {self._run.run_id}; call stop_recording '
                                 'first (nothing was changed)')
        self._check_terrain(terrain_id)
        terrain_dir = self.config.terrain_dir
        binding = terrain_binding(terrain_dir, terrain_id) if terrain_dir is not None else None
        run_id = self._new_run_id(terrain_id)
        bag = BagWriter(self.output_dir / f'{run_id}.mcap', RECORDED_TOPICS).open()
        self._last_sequence = None  # gaps count from the run's first state
        self._run = _ActiveRun(run_id, terrain_id, run_label, bag, binding)
        bag.add_metadata(RUN_METADATA, {'run_id': run_id, 'terrain_id': terrain_id,
                                        'date': self._run.recorder.date, 'run_label': run_label,
                                        **binding_to_metadata(binding)})
        return run_id

    def stop(self, reason: str) -> RunResult:
        """Finish the run in progress: write its JSON and close its bag under final names."""
        run = self._run
        if run is None:
            raise RequestRefused('not recording; call start_recording first (nothing was '
                                 'changed)')
        self._run = None
        extra = {'run_label': run.label, 'bag': f'{run.run_id}.mcap',
                 'messages_dropped': run.dropped}
        recording = run.recorder.finish(reason, extra=extra)
        json_path = self.output_dir / f'{run.run_id}.json'
        with RecordingWriter(json_path) as writer:
            writer.write(recording)
        run.bag.add_metadata(RUN_END_METADATA, {'stop_reason': reason})
        bag_path = run.bag.finish()
        return RunResult(run.run_id, len(recording.footholds), run.dropped, reason,
                         (json_path, bag_path))

    def close_if_recording(self, reason: str) -> RunResult | None:
        """Finish the run in progress, if any (used on shutdown)."""
        return self.stop(reason) if self._run is not None else None

    def on_state(self, data: bytes) -> None:
        """Record one serialized QuadrupedState of the simulator."""
        run = self._run
        if run is None:
            return  # between runs nothing is kept, so nothing is decoded
        try:
            msg = decode_quadruped_state(data)  # ~15x faster than rclpy's deserialize
        except StateDecodeError:
            run.recorder.count_drop('undecodable_state')
            return
        stamp_ns = msg.stamp_ns
        gap = self._sequence_gap(msg.sequence)
        self._last_stamp_ns = stamp_ns
        run.bag.write(STATE_TOPIC, data, stamp_ns)
        recorder = run.recorder
        recorder.count_message(STATE_TOPIC)
        if gap:
            run.dropped += gap
            recorder.count_drop('sequence_gap', gap)
        add_state(recorder, msg, self._command)

    def on_cmd_vel(self, data: bytes, stamp_ns: int | None = None) -> None:
        """Keep the commanded speed and direction; bag it at the latest state stamp."""
        twist = deserialize_message(data, Twist)
        if non_finite(x=twist.linear.x, y=twist.linear.y) is not None:
            if self._run is not None:  # only finite commands are kept (issue #14)
                self._run.recorder.count_drop('cmd_vel_not_finite')
            return
        self._command = command_from_twist(twist.linear.x, twist.linear.y)
        if self._run is not None:
            self._run.bag.write(CMD_VEL_TOPIC, data, self._last_stamp_ns or (stamp_ns or 0))
            self._run.recorder.count_message(CMD_VEL_TOPIC)

    def _sequence_gap(self, sequence: int) -> int:
        last, self._last_sequence = self._last_sequence, sequence
        if last is None or sequence <= last:
            return 0  # first message, or the simulator restarted its count
        return sequence - last - 1

    def _check_terrain(self, terrain_id: str) -> None:
        if not terrain_id or '/' in terrain_id or terrain_id.startswith('.'):
            raise RequestRefused(f'terrain_id {terrain_id!r} is not a terrain identifier; '
                                 'pass the terrain file stem, e.g. terrain_000')
        terrain_dir = self.config.terrain_dir
        if terrain_dir is not None and not (Path(terrain_dir) / f'{terrain_id}.png').is_file():
            raise RequestRefused(f'unknown terrain_id {terrain_id!r}: no {terrain_id}.png in '
                                 f'{terrain_dir}')

    def _new_run_id(self, terrain_id: str) -> str:
        stamp = datetime.now(UTC).strftime('%Y%m%dT%H%M%S%f')[:-3]
        base = f'run_{stamp}_{terrain_id}'
        run_id, n = base, 1
        while any((self.output_dir / f'{run_id}{suffix}').exists()
                  for suffix in ('.json', '.mcap')):
            run_id, n = f'{base}_{n}', n + 1
        return run_id


def add_state(recorder: RunRecorder, msg: StateView, command: tuple[float, float]) -> None:
    """Add one decoded state message to a run; states flagged unhealthy are counted."""
    if msg.status != STATUS_OK:
        recorder.count_drop('unhealthy_state')
        return
    recorder.add_sample(msg.stamp_s, msg.position, msg.orientation, msg.linear_velocity,
                        msg.angular_velocity, *command,
                        msg.feet)
