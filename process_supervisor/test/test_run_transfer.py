"""Chunked, sha256-checked file transfer and run landing, without a Ray cluster."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from foothold_testing.stand_in import MCAP_MAGIC, read_json
from process_supervisor.run_transfer import (
    TransferError,
    discard_run,
    finished_runs,
    land_file,
    offer_run,
    receive_run,
    ship_file,
)
from process_supervisor.verify import verify_recordings


class Store:
    """Stands for the object store: put() keeps bytes under a handle, get() returns them."""

    def __init__(self) -> None:
        self.objects: dict[int, bytes] = {}

    def put(self, data: bytes) -> int:
        handle = len(self.objects)
        self.objects[handle] = data
        return handle

    def get(self, handles: list[int]) -> list[bytes]:
        return [self.objects[h] for h in handles]


def _write_run(folder: Path, stem: str, footholds: int = 3) -> None:
    """A run as the recorder leaves it: a whole MCAP and its JSON."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f'{stem}.mcap').write_bytes(MCAP_MAGIC + b'x' * 100 + MCAP_MAGIC)
    body = {'run': {'footholds': list(range(footholds))}}
    (folder / f'{stem}.json').write_text(json.dumps(body))


def test_a_file_crosses_in_chunks_and_lands_whole(tmp_path: Path) -> None:
    """Several chunks, same bytes on arrival; a resend of the same file is accepted."""
    source = tmp_path / 'a.bin'
    source.write_bytes(bytes(range(256)) * 41)
    store = Store()
    shipped = ship_file(source, store.put, chunk_bytes=1000)
    assert len(shipped.chunks) == 11 and shipped.size_bytes == 256 * 41
    landed = land_file(shipped, tmp_path / 'out', store.get)
    assert landed.read_bytes() == source.read_bytes()
    assert land_file(shipped, tmp_path / 'out', store.get) == landed
    assert [p.name for p in (tmp_path / 'out').iterdir()] == ['a.bin']


def test_two_slots_landing_one_file_at_once_both_get_it(tmp_path: Path) -> None:
    """The other slot's copy lands while this one is mid-way: same bytes, so it is taken."""
    source = tmp_path / 'terrain.png'
    source.write_bytes(b'heights' * 500)
    store = Store()
    shipped = ship_file(source, store.put, chunk_bytes=1000)
    out = tmp_path / 'stage'
    other_landed = []

    def get_while_the_other_slot_lands(handles: list[int]) -> list[bytes]:
        if not other_landed:
            other_landed.append(land_file(shipped, out, store.get))
        return store.get(handles)

    landed = land_file(shipped, out, get_while_the_other_slot_lands)
    assert landed == other_landed[0] and landed.read_bytes() == source.read_bytes()
    assert [p.name for p in out.iterdir()] == ['terrain.png']  # no temporary left


def test_a_different_file_landing_first_is_kept_and_refused(tmp_path: Path) -> None:
    """Another content under the same name appears mid-way: kept, and this landing refused."""
    source = tmp_path / 'terrain.png'
    source.write_bytes(b'heights' * 500)
    store = Store()
    shipped = ship_file(source, store.put, chunk_bytes=1000)
    out = tmp_path / 'stage'

    def get_while_another_file_appears(handles: list[int]) -> list[bytes]:
        out.joinpath('terrain.png').write_bytes(b'other')
        return store.get(handles)

    with pytest.raises(TransferError, match='other content'):
        land_file(shipped, out, get_while_another_file_appears)
    assert (out / 'terrain.png').read_bytes() == b'other'


def test_a_damaged_chunk_is_refused_and_leaves_no_file(tmp_path: Path) -> None:
    """A chunk that changed on the way: TransferError, no final and no temporary file."""
    source = tmp_path / 'a.bin'
    source.write_bytes(b'0123456789' * 10)
    store = Store()
    shipped = ship_file(source, store.put, chunk_bytes=30)
    store.objects[1] = b'X' * 30
    with pytest.raises(TransferError, match='sha256'):
        land_file(shipped, tmp_path / 'out', store.get)
    assert list((tmp_path / 'out').iterdir()) == []


def test_a_run_travels_only_when_whole_and_is_verified_on_arrival(tmp_path: Path) -> None:
    """Partial runs are not offered; a landed run passes verify.py; a cut MCAP is refused."""
    node, driver = tmp_path / 'node', tmp_path / 'driver' / 's001-w0'
    incoming = tmp_path / '.incoming' / 's001-w0'
    _write_run(node, 'run_1', footholds=5)
    (node / '.run_2.mcap.partial').write_bytes(MCAP_MAGIC)
    (node / 'run_3.mcap').write_bytes(MCAP_MAGIC)  # its JSON is not written yet
    assert finished_runs(node) == ['run_1']
    store = Store()
    assert (
        receive_run(offer_run(node, 'run_1', store.put), driver, incoming, store.get, read_json)
        == 5
    )
    report = verify_recordings(driver.parent, read_json)
    assert report.runs_complete == 1 and report.verified and not report.partial_files
    discard_run(node, 'run_1')
    assert finished_runs(node) == []

    _write_run(node, 'run_4')
    (node / 'run_4.mcap').write_bytes(MCAP_MAGIC + b'cut')
    with pytest.raises(TransferError, match='MCAP'):
        receive_run(offer_run(node, 'run_4', store.put), driver, incoming, store.get, read_json)
    assert sorted(p.name for p in driver.iterdir()) == ['run_1.json', 'run_1.mcap']
    assert list(incoming.iterdir()) == []
