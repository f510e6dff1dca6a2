"""Recording verification: whole files under final names, partials only under temp names.

The files here are stand-in JSON, so they are read as plain JSON (not the recorder schema).
"""

from __future__ import annotations

import gzip
import io
import json
from pathlib import Path

from rich.console import Console

from foothold_testing.stand_in import read_json
from process_supervisor.summary import campaign_summary, print_summary
from process_supervisor.verify import MCAP_MAGIC, verify_recordings


def run(
    folder: Path,
    name: str,
    mcap: bytes = MCAP_MAGIC + b'data' + MCAP_MAGIC,
    json_text: str = '{"run_id": "x"}',
) -> None:
    """A run's two files."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f'{name}.mcap').write_bytes(mcap)
    (folder / f'{name}.json').write_text(json_text)


def test_whole_runs_verify(tmp_path: Path) -> None:
    """Two complete runs and a partial left by a kill: verified, partial counted."""
    run(tmp_path / 's001-w0', 'a')
    run(tmp_path / 's001-w1', 'b')
    (tmp_path / 's001-w0' / '.c.mcap.partial').write_bytes(MCAP_MAGIC)
    report = verify_recordings(tmp_path, read_json)
    assert report.verified and report.runs_complete == 2
    assert len(report.partial_files) == 1 and report.unpaired == []


def test_cut_files_under_final_names_fail(tmp_path: Path) -> None:
    """A cut MCAP or a cut JSON under a final name is reported corrupt."""
    run(tmp_path, 'cut_mcap', mcap=MCAP_MAGIC + b'no end')
    run(tmp_path, 'cut_json', json_text='{"run_id": ')
    report = verify_recordings(tmp_path, read_json)
    assert not report.verified and len(report.corrupt) == 2
    assert report.runs_complete == 0


def test_half_a_run_is_unpaired(tmp_path: Path) -> None:
    """A JSON without its MCAP is listed as unpaired (a lost half), not corrupt."""
    (tmp_path / 'lone.json').write_text('{}')
    report = verify_recordings(tmp_path, read_json)
    assert report.verified and report.unpaired == [str(tmp_path / 'lone')]


def plain_or_gzip_json(path: Path) -> object:
    """Stand-in reader of plain or gzip JSON (not the recorder schema)."""
    data = path.read_bytes()
    return json.loads(gzip.decompress(data) if path.name.endswith('.gz') else data)


def test_bytes_per_foothold_counts_both_files_of_whole_runs_only(tmp_path: Path) -> None:
    """A gzip recording pairs with its bag by run name; a lone or hidden file is not counted."""
    body = '{"2024": {"footholds": {"0": {}, "1": {}, "2": {}, "3": {}}}}'
    (tmp_path / 'r1.json.gz').write_bytes(gzip.compress(body.encode()))
    (tmp_path / 'r1.mcap').write_bytes(MCAP_MAGIC + b'x' * 984 + MCAP_MAGIC)
    (tmp_path / 'lone.json').write_text(body)
    (tmp_path / '.r2.mcap.partial').write_bytes(b'y' * 500)
    report = verify_recordings(tmp_path, plain_or_gzip_json)
    whole = (tmp_path / 'r1.json.gz').stat().st_size + 1000
    assert report.runs_complete == 1 and report.unpaired == [str(tmp_path / 'lone')]
    assert report.bytes_complete == whole and report.bytes_partial == 500
    assert report.footholds == 8 and report.footholds_complete == 4
    assert report.bytes_per_foothold == whole / 4
    assert report.to_json()['bytes_per_foothold'] == round(whole / 4, 1)


def test_the_summary_states_the_disk_per_foothold(tmp_path: Path) -> None:
    """summary.json and the printed table give the bytes per foothold of the whole runs."""
    body = '{"2024": {"footholds": {"0": {}, "1": {}}}}'
    (tmp_path / 'recordings' / 's001-w0').mkdir(parents=True)
    (tmp_path / 'recordings' / 's001-w0' / 'r1.json').write_text(body)
    (tmp_path / 'recordings' / 's001-w0' / 'r1.mcap').write_bytes(
        MCAP_MAGIC + b'x' * (3000 - 2 * len(MCAP_MAGIC) - len(body)) + MCAP_MAGIC
    )
    summary = campaign_summary(tmp_path, plain_or_gzip_json)
    assert summary['bytes_per_foothold'] == 1500.0
    out = io.StringIO()
    print_summary(summary, Console(file=out, width=120, color_system=None))
    assert 'disk per foothold' in out.getvalue() and '1.5 kB (JSON + MCAP;' in out.getvalue()
