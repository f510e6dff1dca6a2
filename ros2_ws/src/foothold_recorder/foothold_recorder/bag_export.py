"""A copy of a run's bag with the viewer topics added (for bags recorded without them).

Every message of the source bag is copied unchanged (same bytes, log times and metadata);
the viewer topics are made from its QuadrupedState stream exactly as the recorder makes them
live: the states go through the recorder's RunRecorder (the footholds) and a ViewerScene.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader

from foothold_msgs_py.run_files import BAG_SUFFIX, recording_of, recording_path
from foothold_recorder.bag import BagWriter, TopicInfo, bag_metadata
from foothold_recorder.bag_recording import bag_states, has_foot_position
from foothold_recorder.errors import BagFormatError, RecordingFormatError, ViewerError
from foothold_recorder.recorder_viewer import bag_sink, load_terrain_window
from foothold_recorder.recording import RunRecorder, read_recording
from foothold_recorder.run_session import RUN_METADATA, STATUS_OK, add_state
from foothold_recorder.terrain_binding import binding_from_metadata, file_sha256
from foothold_recorder.topic_names import STATE_TOPIC
from foothold_recorder.viewer_cdr import deserialize
from foothold_recorder.viewer_messages import ROBOT_DESCRIPTION_TOPIC, STRING_TYPE, TF_TOPIC
from foothold_recorder.viewer_topics import ViewerConfig, ViewerScene


@dataclass
class ExportReport:
    """What an export wrote, and what it could not show."""

    path: Path
    states: int = 0
    footholds: int = 0
    counts: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """A few lines for the terminal."""
        topics = ', '.join(f'{topic} {n}' for topic, n in sorted(self.counts.items()))
        lines = [f'{self.path}: {self.states} states, {self.footholds} footholds; added {topics}']
        return '\n'.join(lines + self.notes)


def _default_urdf() -> str:
    """The simulator's robot (foothold_sim's default parameters; the simulator has no others)."""
    from foothold_sim.robot_description import robot_urdf

    return robot_urdf()


def _source_topics(path: Path) -> dict[str, TopicInfo]:
    """The source bag's topics, each with the schema text the bag stored."""
    try:
        with open(path, 'rb') as stream:
            summary = make_reader(stream).get_summary()
    except (McapError, EOFError, ValueError, OSError, struct.error) as err:
        raise BagFormatError(f'{path}: not a complete MCAP bag ({err})') from err
    if summary is None:
        raise BagFormatError(f'{path}: the bag has no summary; it was not finished.')
    topics = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        topics[channel.topic] = TopicInfo(
            channel.topic, schema.name, definition=schema.data.decode(errors='replace')
        )
    return topics


def _terrain(terrains: Path | None, run: dict[str, str], config: ViewerConfig, notes: list[str]):
    if terrains is None:
        notes.append('no --terrains given: no /terrain cloud')
        return None
    png = Path(terrains) / f'{run["terrain_id"]}.png'
    if not png.is_file():
        raise ViewerError(f"no {png.name} in {terrains}; pass the folder of the run's terrain")
    binding = binding_from_metadata(run)
    if binding is not None and binding.get('png_sha256') not in (None, file_sha256(png)):
        raise ViewerError(
            f"{png} is not the terrain the run walked on (its sha256 differs from the bag's "
            "terrain binding); pass the folder of the run's own terrain"
        )
    return load_terrain_window(png, config)


def export_viewer_bag(
    source: str | os.PathLike[str],
    out: str | os.PathLike[str],
    terrains: str | os.PathLike[str] | None = None,
    urdf_file: str | os.PathLike[str] | None = None,
    config: ViewerConfig | None = None,
) -> ExportReport:
    """Write `out`: `source` plus the viewer topics. Refuses an existing `out`, a bag that is
    not a Foothold run or already has the viewer topics; `out` appears only when whole."""
    source, out = Path(source), Path(out)
    config = config or ViewerConfig()
    if not source.is_file():
        raise BagFormatError(f'{source}: no such bag; pass the .mcap of a recorded run')
    if out.exists():
        raise ViewerError(f'{out} exists; an export never overwrites, choose another --out')
    if out.resolve() == source.resolve():
        raise ViewerError('--out names the source bag; choose another file')
    topics = _source_topics(source)  # first: it refuses what is not a whole MCAP file
    metadata = bag_metadata(source)
    run = metadata.get(RUN_METADATA)
    if run is None:
        raise BagFormatError(
            f'{source}: no {RUN_METADATA!r} metadata; only bags written by the Foothold '
            'recorder carry the run the viewer topics are made from'
        )
    if TF_TOPIC in topics:
        raise ViewerError(f'{source} already has the viewer topics; nothing to add')
    if STATE_TOPIC not in topics:
        raise BagFormatError(f'{source}: no {STATE_TOPIC} messages; nothing to show')
    report = ExportReport(out)
    terrain = _terrain(Path(terrains) if terrains else None, run, config, report.notes)
    urdf = Path(urdf_file).read_text() if urdf_file else _default_urdf()
    recorder = RunRecorder(run['terrain_id'], run['run_id'], date=run.get('date'))
    with BagWriter(out, topics) as bag:
        for name, record in metadata.items():
            bag.add_metadata(name, record)
        scene = ViewerScene(bag_sink(bag), config, terrain)
        scene.set_robot_description(urdf)
        for message, state in bag_states(source):
            bag.write(message.topic, message.data, message.log_time_ns)
            if message.topic == ROBOT_DESCRIPTION_TOPIC:
                scene.set_robot_description(deserialize(message.data, STRING_TYPE).data)
            if state is None:
                continue
            report.states += 1
            add_state(recorder, state, (0.0, 0.0))
            if state.status == STATUS_OK:
                with_foot_position = has_foot_position(message)
                scene.on_state(
                    message.data, state.stamp_ns, recorder, with_foot_position=with_foot_position
                )
    report.footholds = recorder.footholds_started
    report.counts = dict(scene.counts)
    stem = source.name[: -len(BAG_SUFFIX)] if source.name.endswith(BAG_SUFFIX) else source.stem
    beside = recording_of(source.parent, stem) or recording_path(source.parent, stem)
    _check_against_json(beside, report)
    return report


def _check_against_json(json_path: Path, report: ExportReport) -> None:
    """Compare the footholds with the run's JSON next to the bag, when there is one."""
    if not json_path.is_file():
        report.notes.append(f'no {json_path.name} beside the bag: footholds not cross-checked')
        return
    try:
        expected = len(read_recording(json_path).footholds)
    except RecordingFormatError as err:
        report.notes.append(f'{json_path.name} unreadable ({err}): footholds not cross-checked')
        return
    if expected != report.footholds:
        report.notes.append(
            f'warning: {json_path.name} has {expected} footholds, the bag {report.footholds}'
        )
    else:
        report.notes.append(f'footholds match {json_path.name} ({expected})')
