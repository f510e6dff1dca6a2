"""Fast DDS /dev/shm cleanup: files of dead processes go, files of live processes stay."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from process_supervisor.shm_cleanup import clean_dead_shm_files, group_name

SEGMENT = 'fastrtps_0123456789abcdef'
PORT = 'fastrtps_port7411'
PORT_FILES = (PORT, f'{PORT}_el', f'sem.{PORT}_mutex')
HOLD_OPEN = (
    'import sys, time; f = open(sys.argv[1], "rb"); print("ready", flush=True); time.sleep(60)'
)
HOLD_MAPPED = (
    'import mmap, os, sys, time\n'
    'fd = os.open(sys.argv[1], os.O_RDWR)\n'
    'm = mmap.mmap(fd, 4096)\n'
    'os.close(fd)\n'  # only the mapping remains, as for a Fast DDS segment
    'print("ready", flush=True)\n'
    'time.sleep(60)\n'
)
HOLD_LOCK = (
    'import fcntl, os, sys, time\n'
    'fd = os.open(sys.argv[1], os.O_RDONLY)\n'
    'fcntl.flock(fd, fcntl.LOCK_SH)\n'
    'print("ready", flush=True)\n'
    'time.sleep(60)\n'
)


@pytest.fixture
def holders() -> Iterator[list[subprocess.Popen[str]]]:
    """Child processes holding shm files; killed at the end."""
    procs: list[subprocess.Popen[str]] = []
    yield procs
    for proc in procs:
        proc.kill()
        proc.wait()


def hold(holders: list, code: str, path: Path) -> subprocess.Popen[str]:
    """Start a child running code on path and wait until it holds the file."""
    proc = subprocess.Popen(
        [sys.executable, '-c', code, str(path)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None and proc.stdout.readline().strip() == 'ready'
    holders.append(proc)
    return proc


def make(shm: Path, *names: str) -> list[Path]:
    """Create files of 4 KiB (mappable) in shm."""
    paths = [shm / name for name in names]
    for path in paths:
        path.write_bytes(b'\0' * 4096)
    return paths


def test_group_names_tie_segment_lock_and_mutex() -> None:
    """Segment + _el, and port + _el + sem.*_mutex, form one group each."""
    assert group_name(f'{SEGMENT}_el') == SEGMENT
    assert {group_name(n) for n in PORT_FILES} == {PORT}
    assert group_name('fastdds_port7000_sl') == 'fastdds_port7000'
    assert group_name('other_file') is None and group_name('sem.other') is None


def test_removes_files_of_dead_processes_only(tmp_path: Path, holders: list) -> None:
    """Open, mapped and locked files survive; a dead process's files and nothing else go."""
    shm = tmp_path / 'shm'
    shm.mkdir()
    dead = make(shm, 'fastrtps_deaddeaddeaddead', 'fastrtps_deaddeaddeaddead_el', *PORT_FILES)
    (opened,) = make(shm, 'fastrtps_0000000000000001')
    mapped, mapped_lock = make(shm, 'fastrtps_0000000000000002', 'fastrtps_0000000000000002_el')
    (unrelated,) = make(shm, 'not_fast_dds')
    # The creator of `dead` exited; the others are held by live children.
    subprocess.run(
        [sys.executable, '-c', HOLD_OPEN.replace('time.sleep(60)', 'pass'), str(dead[0])],
        check=True,
        capture_output=True,
    )
    hold(holders, HOLD_OPEN, opened)
    hold(holders, HOLD_MAPPED, mapped)

    report = clean_dead_shm_files(shm, min_age_s=0.0)

    assert sorted(report.removed_files) == sorted(p.name for p in dead)
    assert not any(p.exists() for p in dead)
    assert opened.exists() and mapped.exists() and mapped_lock.exists() and unrelated.exists()
    assert sorted(report.in_use) == [opened.name, mapped.name]


def test_held_lock_protects_a_group_of_an_invisible_process(tmp_path: Path, holders: list) -> None:
    """Even when /proc shows no user (another PID namespace), a held flock keeps the group."""
    shm = tmp_path / 'shm'
    shm.mkdir()
    locked = make(shm, 'fastrtps_aaaaaaaaaaaaaaaa', 'fastrtps_aaaaaaaaaaaaaaaa_el')
    free = make(shm, 'fastrtps_bbbbbbbbbbbbbbbb', 'fastrtps_bbbbbbbbbbbbbbbb_el')
    hold(holders, HOLD_LOCK, locked[1])
    blind = tmp_path / 'empty_proc'
    blind.mkdir()

    report = clean_dead_shm_files(shm, min_age_s=0.0, proc_root=blind)

    assert all(p.exists() for p in locked)
    assert not any(p.exists() for p in free)
    assert report.in_use == ['fastrtps_aaaaaaaaaaaaaaaa']


def test_young_files_are_kept(tmp_path: Path) -> None:
    """A file younger than min_age_s may be in creation: never removed."""
    shm = tmp_path / 'shm'
    shm.mkdir()
    files = make(shm, *PORT_FILES)
    report = clean_dead_shm_files(shm, min_age_s=60.0)
    assert all(p.exists() for p in files) and report.too_young == [PORT]


def test_symlinks_and_missing_folder_are_ignored(tmp_path: Path) -> None:
    """Only regular files are candidates; a missing folder is an empty report."""
    shm = tmp_path / 'shm'
    shm.mkdir()
    (target,) = make(tmp_path, 'precious')
    (shm / 'fastrtps_link').symlink_to(target)
    assert clean_dead_shm_files(shm, min_age_s=0.0).removed_files == []
    assert target.exists()
    assert clean_dead_shm_files(tmp_path / 'nowhere').removed_files == []
