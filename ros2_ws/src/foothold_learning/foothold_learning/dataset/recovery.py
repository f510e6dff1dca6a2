"""Recovery instead of loss: a run whose JSON is damaged is rebuilt from its MCAP bag.

A bag that holds the state stream (recorded with `--bag-states`, and every bag before recording
format 4) rebuilds its run, so a truncated or corrupt `run_*.json.gz` next to such an intact
`run_*.mcap` loses nothing; a default bag (no state stream) cannot stand in and the run is
reported unreadable. The other way round, a cut bag next to an intact recording is read from
the recording and named in a warning.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from foothold_learning.dataset.inputs import INPUT_ERRORS, reader_for, sibling_bag
from foothold_msgs_py.run_files import bag_is_whole
from foothold_recorder.recording import Recording


@dataclass(frozen=True)
class Recovered:
    """A run read from its bag because its JSON could not be read."""

    json_path: Path
    bag_path: Path
    json_error: str

    def describe(self) -> str:
        """One line for the build report."""
        return f'{self.json_path} unreadable ({self.json_error}); rebuilt from {self.bag_path}'


def read_with_recovery(path: Path) -> tuple[Recording, Recovered | None]:
    """Read one input; a JSON that fails is replaced by its sibling bag when that reads."""
    reader = reader_for(path)
    try:
        return reader(path), None
    except INPUT_ERRORS as err:
        bag = sibling_bag(path)
        if bag is None or not bag.is_file():
            raise
        json_error = f'{type(err).__name__}: {err}'
    try:
        recording = reader_for(bag)(bag)
    except INPUT_ERRORS as bag_err:
        raise type(bag_err)(
            f'{json_error}; its bag {bag.name} is unreadable too: {bag_err}'
        ) from bag_err
    return recording, Recovered(path, bag, json_error)


def cut_bag_warning(path: Path) -> str | None:
    """A warning naming the bag beside a recording read whole, if that bag is cut or empty."""
    bag = sibling_bag(path)
    if bag is None or not bag.is_file():
        return None
    try:
        if bag_is_whole(bag):
            return None
        size = bag.stat().st_size
    except OSError as err:
        return f'its bag {bag} cannot be read ({err.strerror or err}); the run is read from it'
    return (
        f'its bag {bag} is truncated ({size} bytes, no closing MCAP magic): the run is read'
        ' from the recording; replay and viewers cannot use that bag'
    )
