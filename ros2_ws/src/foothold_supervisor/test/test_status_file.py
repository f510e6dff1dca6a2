"""The status file: the contract's fields, valid JSON, replaced atomically."""

from __future__ import annotations

import json
import os
import threading

import pytest

from foothold_supervisor.errors import StatusFileError
from foothold_supervisor.status_file import (
    SupervisorStatus,
    read_status_file,
    write_status_file,
)

CONTRACT_KEYS = {
    'wall_time',
    'sim_time_s',
    'runs_started',
    'runs_completed',
    'footholds_recorded',
    'current_run_id',
    'last_stop_reason',
}


def status(**overrides) -> SupervisorStatus:
    """A status with plausible values."""
    values = {
        'wall_time': 1.7e9,
        'sim_time_s': 12.5,
        'runs_started': 3,
        'runs_completed': 2,
        'footholds_recorded': 410,
        'current_run_id': 'terrain_003_0003',
        'last_stop_reason': 'roll_pitch',
    }
    values.update(overrides)
    return SupervisorStatus(**values)


def test_write_read_round_trip(tmp_path):
    path = tmp_path / 'status.json'
    for value in (status(), status(current_run_id=None, last_stop_reason=None)):
        write_status_file(path, value)
        assert read_status_file(path) == value


def test_file_holds_exactly_the_contract_fields(tmp_path):
    path = tmp_path / 'sub' / 'status.json'  # parent directories are created
    write_status_file(path, status(current_run_id=None))
    data = json.loads(path.read_text())
    assert set(data) == CONTRACT_KEYS
    assert data['current_run_id'] is None
    assert isinstance(data['runs_started'], int) and isinstance(data['sim_time_s'], float)


def test_replace_leaves_no_temporary_files_and_a_readable_mode(tmp_path):
    path = tmp_path / 'status.json'
    for runs in range(5):
        write_status_file(path, status(runs_started=runs))
    assert [p.name for p in tmp_path.iterdir()] == ['status.json']
    assert read_status_file(path).runs_started == 4
    assert os.stat(path).st_mode & 0o044  # not the 0600 of mkstemp


@pytest.mark.slow
def test_reader_never_sees_a_partial_file(tmp_path):
    path = tmp_path / 'status.json'
    write_status_file(path, status())
    stop = threading.Event()
    errors: list[str] = []

    def read_loop() -> None:
        while not stop.is_set():
            try:
                json.loads(path.read_text())
            except (json.JSONDecodeError, FileNotFoundError) as err:
                errors.append(repr(err))

    reader = threading.Thread(target=read_loop)
    reader.start()
    try:
        for runs in range(300):
            write_status_file(path, status(runs_started=runs, current_run_id='x' * runs))
    finally:
        stop.set()
        reader.join()
    assert errors == []


def test_unwritable_location_raises_status_file_error(tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('')
    with pytest.raises(StatusFileError, match='status_file'):
        write_status_file(blocker / 'status.json', status())


def test_nan_is_refused_and_old_file_kept(tmp_path):
    path = tmp_path / 'status.json'
    write_status_file(path, status())
    with pytest.raises(ValueError):
        write_status_file(path, status(sim_time_s=float('nan')))
    assert read_status_file(path) == status()


def test_reading_a_foreign_file_names_the_missing_keys(tmp_path):
    path = tmp_path / 'status.json'
    path.write_text('{"wall_time": 1.0}')
    with pytest.raises(StatusFileError, match='runs_started'):
        read_status_file(path)
    path.write_text('[1, 2')
    with pytest.raises(StatusFileError, match='cannot read'):
        read_status_file(path)
