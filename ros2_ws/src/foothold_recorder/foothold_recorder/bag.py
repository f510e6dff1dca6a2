"""MCAP bags that rosbag2 (Jazzy) opens as a single file: profile ros2, cdr, ros2msg schemas.

Messages arrive already serialized (rclpy raw subscriptions), so writing costs no CDR work.
A bag is written under a hidden temporary name and renamed only when finished, so a crash
never leaves a half bag under a final name.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from foothold_msgs_py.atomic_file import FinalNameTakenError, publish
from foothold_recorder.errors import BagFormatError, RecordingExistsError
from foothold_recorder.message_definitions import message_definition

PROFILE = 'ros2'
MESSAGE_ENCODING = 'cdr'
SCHEMA_ENCODING = 'ros2msg'
# rosbag2 stores durations as sec/nsec; this pair is its "infinite" (RMW_DURATION_INFINITE).
_INFINITE = '    sec: 9223372036\n    nsec: 854775807\n'
# Chunks of 256 KiB: at a few kHz of 1 KB messages a chunk closes every ~0.1 s of wall time.
CHUNK_SIZE_BYTES = 256 * 1024


@dataclass(frozen=True)
class TopicInfo:
    """A recorded topic: name, type as `pkg/msg/Type`, and the QoS it was offered with.

    `depth` 0 means KEEP_ALL history. `definition` is the schema text to store ('' reads it
    from the installed .msg files).
    """

    name: str
    type_name: str
    reliable: bool = True
    depth: int = 0
    transient_local: bool = False  # latched, as /robot_description is
    definition: str = ''

    def offered_qos_profiles(self) -> str:
        """QoS metadata in the YAML form rosbag2 Jazzy writes (numeric enums)."""
        history = 2 if self.depth == 0 else 1  # rmw: 1 KEEP_LAST, 2 KEEP_ALL
        return (
            f'- history: {history}\n  depth: {self.depth}\n'
            f'  reliability: {1 if self.reliable else 2}\n'
            f'  durability: {1 if self.transient_local else 2}\n'  # rmw: 1 TRANSIENT_LOCAL
            f'  deadline:\n{_INFINITE}  lifespan:\n{_INFINITE}  liveliness: 1\n'
            f'  liveliness_lease_duration:\n{_INFINITE}'
            '  avoid_ros_namespace_conventions: false\n'
        )


def partial_path(path: Path) -> Path:
    """The hidden name a file has while it is being written."""
    return path.with_name(f'.{path.name}.partial')


class BagWriter:
    """Write one MCAP bag; a context manager whose `finish()` is idempotent."""

    def __init__(self, path: str | os.PathLike[str], topics: Mapping[str, TopicInfo]) -> None:
        self.path = Path(path)
        self._topics = dict(topics)
        self._partial = partial_path(self.path)
        self._file: BinaryIO | None = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self.message_count = 0
        self._finished = False

    def open(self) -> BagWriter:
        """Create the temporary file and register a schema and channel per topic."""
        if self.path.exists():
            raise RecordingExistsError(
                f'{self.path} exists; a bag is never overwritten. Choose another run id or '
                'output directory.'
            )
        self._file = open(self._partial, 'xb')  # noqa: SIM115 (closed in finish)
        self._writer = Writer(
            self._file, chunk_size=CHUNK_SIZE_BYTES, compression=CompressionType.ZSTD
        )
        self._writer.start(profile=PROFILE, library='foothold_recorder')
        for topic in self._topics.values():
            self._register(topic)
        return self

    def add_topic(self, topic: TopicInfo) -> None:
        """Register one more topic (once) after open(), e.g. when its first message comes."""
        if self._writer is None:
            raise BagFormatError(f'{self.path}: add_topic() before open() or after finish()')
        if topic.name not in self._channels:
            self._topics[topic.name] = topic
            self._register(topic)

    def has_topic(self, name: str) -> bool:
        """Whether a topic of this name is registered."""
        return name in self._channels

    def _register(self, topic: TopicInfo) -> None:
        schema_id = self._writer.register_schema(
            name=topic.type_name,
            encoding=SCHEMA_ENCODING,
            data=(topic.definition or message_definition(topic.type_name)).encode(),
        )
        self._channels[topic.name] = self._writer.register_channel(
            topic=topic.name,
            message_encoding=MESSAGE_ENCODING,
            schema_id=schema_id,
            metadata={'offered_qos_profiles': topic.offered_qos_profiles()},
        )
        self._sequence[topic.name] = 0

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Store a named string map in the bag (the run's identity, its stop reason)."""
        if self._writer is None:
            raise BagFormatError(f'{self.path}: add_metadata() before open() or after finish()')
        self._writer.add_metadata(name, {key: str(value) for key, value in data.items()})

    def write(
        self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Append one serialized (CDR) message of a registered topic."""
        if self._writer is None:
            raise BagFormatError(f'{self.path}: write() before open() or after finish()')
        self._sequence[topic] += 1
        self._writer.add_message(
            channel_id=self._channels[topic],
            log_time=log_time_ns,
            data=data,
            publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
            sequence=self._sequence[topic],
        )
        self.message_count += 1

    def finish(self) -> Path:
        """Write the summary, fsync and move the bag to its final name (once)."""
        if self._finished:
            return self.path
        if self._writer is None or self._file is None:
            raise BagFormatError(f'{self.path}: finish() before open()')
        self._writer.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        try:
            publish(self._partial, self.path)  # never overwrites, even in a race
        except FinalNameTakenError as err:
            raise RecordingExistsError(
                f'{self.path} appeared while recording; kept the bag as {self._partial}.'
            ) from err
        self._finished = True
        self._writer = None
        return self.path

    def abort(self) -> None:
        """Drop an unfinished bag (its temporary file), for example when a run is discarded."""
        if self._file is not None and not self._file.closed:
            with contextlib.suppress(OSError):  # a full disk cannot take the buffer: it goes
                self._file.close()
        self._partial.unlink(missing_ok=True)
        self._writer = None

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.finish()
        else:
            self.abort()


@dataclass(frozen=True)
class BagMessage:
    """One message read back from a bag, still serialized."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    schema_text: str = ''  # the ros2msg definition the bag stored for the type


def read_bag(path: str | os.PathLike[str]) -> Iterator[BagMessage]:
    """Yield the messages of a bag in log-time order; refuse files that are not whole bags."""
    path = Path(path)
    try:
        with open(path, 'rb') as stream:
            reader = make_reader(stream)
            header = reader.get_header()
            if header.profile != PROFILE:
                raise BagFormatError(
                    f'{path}: MCAP profile {header.profile!r}, expected '
                    f"'{PROFILE}'; is this a ROS 2 bag?"
                )
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                yield BagMessage(
                    channel.topic,
                    schema.name,
                    message.data,
                    message.log_time,
                    schema.data.decode(errors='replace'),
                )
    except (McapError, EOFError, ValueError, OSError) as err:
        raise BagFormatError(
            f'{path}: not a complete MCAP bag ({err}); a bag whose '
            'recording crashed is never renamed to its final name.'
        ) from err


def bag_metadata(path: str | os.PathLike[str]) -> dict[str, dict[str, str]]:
    """Return the bag's metadata records by name."""
    try:
        with open(path, 'rb') as stream:
            return {
                record.name: dict(record.metadata)
                for record in make_reader(stream).iter_metadata()
            }
    except (McapError, EOFError, ValueError, OSError) as err:
        raise BagFormatError(f'{path}: cannot read the bag metadata ({err})') from err


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Return {topic: type name} of a bag from its summary."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    if summary is None:
        raise BagFormatError(f'{path}: the bag has no summary; it was not finished.')
    return {
        channel.topic: summary.schemas[channel.schema_id].name
        for channel in summary.channels.values()
    }
