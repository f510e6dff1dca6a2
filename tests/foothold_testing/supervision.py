"""Helpers for tests of supervised graphs (ours and the lead's fault-injection tests)."""

from __future__ import annotations

import json
import struct
import time
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import psutil

from foothold_testing.waiting import WAIT_S
from process_supervisor.config import BackoffPolicy, StopEscalation, WorkerConfig
from process_supervisor.states import WorkerState
from process_supervisor.terrain_choice import TerrainFile

TICK_S = 0.02
SMALL_TERRAIN_PX = 33
FAST = WorkerConfig(
    # Stand-ins write their first status in well under a second when idle; at a load of 9 on
    # two cores a 5 s grace restarted a healthy graph at start (test_states saw instance 2).
    # Tests of the start hang set their own.
    start_grace_period_s=15.0,
    # Long enough that a stand-in descheduled on a loaded machine is not taken for hung.
    hang_timeout_s=3.0,
    foothold_stall_timeout_s=None,
    stuck_process_timeout_s=0.3,
    max_graph_lifetime_s=None,
    healthy_uptime_s=5.0,
    max_fast_failures=5,
    backoff=BackoffPolicy(initial_s=0.05, factor=2.0, max_s=1.0),
    stop=StopEscalation(sigint_timeout_s=1.0, sigterm_timeout_s=0.5, sigkill_timeout_s=2.0),
)


def write_png(path: Path, width: int = 4, height: int = 4) -> None:
    """A valid 16-bit greyscale PNG (all zero heights)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        """One PNG chunk with its CRC."""
        return (
            struct.pack('>I', len(data))
            + kind
            + data
            + struct.pack('>I', zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    header = struct.pack('>IIBBBBB', width, height, 16, 0, 0, 0, 0)
    rows = b''.join(b'\x00' + b'\x00\x00' * width for _ in range(height))
    path.write_bytes(
        b'\x89PNG\r\n\x1a\n'
        + chunk(b'IHDR', header)
        + chunk(b'IDAT', zlib.compress(rows))
        + chunk(b'IEND', b'')
    )


def make_terrains(folder: Path, count: int = 2) -> list[TerrainFile]:
    """count small terrains <id>.png + <id>.json (real ones if foothold_sim is importable)."""
    folder.mkdir(parents=True, exist_ok=True)
    terrains = []
    try:
        from foothold_sim import terrain as library
    except ImportError:
        library = None
    for index in range(count):
        terrain_id = f't{index}'
        if library is not None:
            config = library.TerrainConfig(size_px=SMALL_TERRAIN_PX)
            library.save_terrain(library.generate_terrain(config, index, terrain_id), folder)
            terrains.append(
                TerrainFile(
                    terrain_id, folder / f'{terrain_id}.png', folder / f'{terrain_id}.json'
                )
            )
            continue
        write_png(folder / f'{terrain_id}.png')
        (folder / f'{terrain_id}.json').write_text(
            json.dumps({'terrain_id': terrain_id, 'resolution_m': 0.01, 'max_height_m': 0.06})
        )
        terrains.append(
            TerrainFile(terrain_id, folder / f'{terrain_id}.png', folder / f'{terrain_id}.json')
        )
    return terrains


def drive(target: Any, until: Callable[[], bool], timeout_s: float = WAIT_S) -> float:
    """Tick target until until() holds; fail after timeout_s. Returns the time it took."""
    start = time.monotonic()
    while not until():
        now = time.monotonic()
        if now - start > timeout_s:
            state = getattr(target, 'state', None)
            raise AssertionError(f'condition not reached within {timeout_s} s (state {state})')
        target.tick(now)
        time.sleep(TICK_S)
    return time.monotonic() - start


def in_state(worker: Any, *states: WorkerState) -> Callable[[], bool]:
    """Predicate: the worker is in one of the states."""
    return lambda: worker.state in states


def gone(pid: int) -> bool:
    """True if the process no longer exists (a zombie of an unreaping init counts as gone)."""
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True
