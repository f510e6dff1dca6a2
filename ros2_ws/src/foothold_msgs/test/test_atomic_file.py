"""The atomic-file helper: whole files, never-overwrite holds in a race, replace when asked."""

from __future__ import annotations

import json
import multiprocessing
import os
from pathlib import Path

import pytest

from foothold_msgs_py.atomic_file import (
    AtomicFile,
    FinalNameTakenError,
    atomic_path,
    new_temp_beside,
    publish,
    write_bytes,
    write_json,
)
from foothold_msgs_py.file_mode import usual_file_mode

PAYLOAD_BYTES = 4 * 1024 * 1024  # large enough that a torn file would show
RACE_ROUNDS = 5
WRITERS = 2


def _race_writer(final: str, marker: int, barrier, results) -> None:
    tmp = new_temp_beside(final)
    tmp.write_bytes(bytes([marker]) * PAYLOAD_BYTES)
    barrier.wait()
    try:
        publish(tmp, final)
        results.put((marker, 'won'))
    except FinalNameTakenError as err:
        tmp.unlink()
        results.put((marker, f'lost: {err}'))


def test_two_processes_publishing_one_name_exactly_one_wins(tmp_path: Path) -> None:
    ctx = multiprocessing.get_context('fork')
    for round_ in range(RACE_ROUNDS):
        final = tmp_path / f'race{round_}.bin'
        barrier, results = ctx.Barrier(WRITERS), ctx.Queue()
        procs = [
            ctx.Process(target=_race_writer, args=(str(final), m + 1, barrier, results))
            for m in range(WRITERS)
        ]
        for proc in procs:
            proc.start()
        outcomes = dict(results.get(timeout=30) for _ in procs)
        for proc in procs:
            proc.join(timeout=30)
        winners = [m for m, o in outcomes.items() if o == 'won']
        assert len(winners) == 1, outcomes
        loser = next(o for o in outcomes.values() if o != 'won')
        assert 'never overwritten' in loser
        assert final.read_bytes() == bytes([winners[0]]) * PAYLOAD_BYTES
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        f'race{r}.bin' for r in range(RACE_ROUNDS)
    ]


def test_never_overwrite_and_replace_when_asked(tmp_path: Path) -> None:
    final = tmp_path / 'a.json'
    write_json(final, {'v': 1})
    with pytest.raises(FinalNameTakenError, match='never overwritten'):
        write_json(final, {'v': 2})
    assert json.loads(final.read_text()) == {'v': 1}
    write_json(final, {'v': 3}, replace=True)
    assert json.loads(final.read_text()) == {'v': 3}
    assert os.stat(final).st_mode & 0o777 == usual_file_mode()
    assert [p.name for p in tmp_path.iterdir()] == ['a.json']


def test_failed_writes_leave_nothing(tmp_path: Path) -> None:
    final = tmp_path / 'b.h5'
    with pytest.raises(RuntimeError), atomic_path(final) as tmp:
        tmp.write_bytes(b'half')
        raise RuntimeError('writer crashed')
    with pytest.raises(RuntimeError), AtomicFile(final) as out:
        out.write(b'half')
        raise RuntimeError('writer crashed')
    assert list(tmp_path.iterdir()) == []
    write_bytes(final, b'whole')
    assert final.read_bytes() == b'whole'
