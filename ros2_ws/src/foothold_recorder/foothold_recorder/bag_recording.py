"""A Recording rebuilt from a run's MCAP bag alone, exactly as the recorder built its JSON."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

from foothold_msgs_py.quadruped_state_cdr import (
    StateDecodeError,
    StateView,
    decode_quadruped_state,
)
from foothold_msgs_py.twist_cdr import TwistDecodeError, decode_twist
from foothold_recorder.bag import BagMessage, bag_metadata, bag_topics, read_bag
from foothold_recorder.errors import BagFormatError
from foothold_recorder.precision import STORED_DTYPE
from foothold_recorder.recording import Recording, RunRecorder, command_from_twist
from foothold_recorder.run_session import RUN_END_METADATA, RUN_METADATA, add_state
from foothold_recorder.terrain_binding import binding_from_metadata
from foothold_recorder.topic_names import CMD_VEL_TOPIC, STATE_TOPIC

# The schema line that bags written since recording format 2 carry in FootState.
FOOT_POSITION_FIELD = 'geometry_msgs/Point foot_position'


def has_foot_position(message: BagMessage) -> bool:
    """Whether the bag's QuadrupedState schema has FootState.foot_position (format 2)."""
    return FOOT_POSITION_FIELD in message.schema_text


def bag_states(path: Path) -> Iterator[tuple[BagMessage, StateView | None]]:
    """Every message of a bag in log-time order, with its decoded QuadrupedState (None for
    other topics); the state layout (with or without foot_position) comes from the schema."""
    with_foot_position = None  # from the bag's schema, once
    for index, message in enumerate(read_bag(path)):
        if message.topic != STATE_TOPIC:
            yield message, None
            continue
        if with_foot_position is None:
            with_foot_position = has_foot_position(message)
        try:
            yield message, decode_quadruped_state(message.data, with_foot_position)
        except StateDecodeError as err:
            raise BagFormatError(f'{path}: message {index} on {STATE_TOPIC}: {err}') from err


def read_bag_as_recording(path: str | os.PathLike[str], dtype: type = STORED_DTYPE) -> Recording:
    """Replay a bag through the recorder's segmentation; refuses bags of unknown runs and
    bags without the state stream. `dtype` np.float64 keeps the messages' full precision."""
    path = Path(path)
    metadata = bag_metadata(path)
    run = metadata.get(RUN_METADATA)
    if run is None:
        raise BagFormatError(
            f'{path}: no {RUN_METADATA!r} metadata; only bags written by the '
            'Foothold recorder carry the terrain and run identity.'
        )
    if STATE_TOPIC not in bag_topics(path):
        raise BagFormatError(
            f'{path}: no {STATE_TOPIC} stream; the bag was recorded without the states '
            "(the default: they are in the run's .json.gz), read that file instead, or record "
            'with --bag-states for bags that rebuild their run alone'
        )
    recorder = RunRecorder(
        run['terrain_id'],
        run['run_id'],
        date=run['date'],
        terrain=binding_from_metadata(run),
        dtype=dtype,
    )
    command = (0.0, 0.0)
    for index, (message, state) in enumerate(bag_states(path)):
        if state is not None:
            recorder.count_message(STATE_TOPIC)
            add_state(recorder, state, command)
        elif message.topic == CMD_VEL_TOPIC:
            try:
                twist = decode_twist(message.data)
            except TwistDecodeError as err:
                raise BagFormatError(f'{path}: message {index} on {CMD_VEL_TOPIC}: {err}') from err
            command = command_from_twist(twist.linear_x, twist.linear_y)
    stop_reason = metadata.get(RUN_END_METADATA, {}).get('stop_reason', 'unknown')
    return recorder.finish(
        stop_reason, extra={'run_label': run.get('run_label', ''), 'source': 'bag'}
    )
