"""Stand-in graph nodes (plain Python, no ROS) for tests, fault injection and bench self-checks.

Run as a script, this file behaves like one node of a graph from the supervisor's point of
view: the robot supervisor role writes the status file, the recorder role writes finished
recordings under final names (temporary names first), every role can crash, hang, stop
itself, ignore signals or leave grandchildren behind. Only the standard library is used, so
the children need nothing installed.
"""

from __future__ import annotations

import argparse
import atexit
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from foothold_msgs_py.atomic_file import publish, write_bytes
from foothold_msgs_py.run_files import MCAP_MAGIC
from foothold_msgs_py.status_schema import SupervisorStatus, write_status

SCRIPT = Path(__file__).resolve()
_LOOP_S = 0.02
# A grandchild ignoring SIGINT/SIGTERM; it writes its pid (atomically) once it ignores them.
_GRANDCHILD_CODE = (
    'import os, signal, sys, time\n'
    'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
    'signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
    'if sys.argv[1:]:\n'
    '    open(sys.argv[1] + ".tmp", "w").write(str(os.getpid()))\n'
    '    os.replace(sys.argv[1] + ".tmp", sys.argv[1])\n'
    'time.sleep(600)\n'
)
_stop_requested = False


def read_json(path: Path) -> Any:
    """Reader of the stand-in recorder's files (plain JSON, not the real recording schema)."""
    with open(path, encoding='utf-8') as file:
        return json.load(file)


class StandInGraph:
    """GraphBuilder spawning three stand-in nodes named like the real ones."""

    read_recording = staticmethod(read_json)

    def __init__(
        self,
        flags: Mapping[str, Sequence[str]] | None = None,
        *,
        per_worker: Mapping[int, Mapping[str, Sequence[str]]] | None = None,
        per_instance: Mapping[int, Mapping[str, Sequence[str]]] | None = None,
    ) -> None:
        """flags: extra arguments per node name; per_worker/per_instance add more."""
        self.flags = dict(flags or {})
        self.per_worker = dict(per_worker or {})
        self.per_instance = dict(per_instance or {})

    def __call__(self, launch: Any) -> list[Any]:
        """Commands for one graph start (launch is a GraphLaunch)."""
        from process_supervisor.process_group import Command

        base = [sys.executable, str(SCRIPT)]
        roles = {
            'simulator': ['--role', 'simulator'],
            'robot_supervisor': [
                '--role',
                'robot_supervisor',
                '--status-file',
                str(launch.status_file),
            ],
            'recorder': ['--role', 'recorder', '--output-dir', str(launch.recordings_dir)],
        }
        commands = []
        for name, args in roles.items():
            extra = [
                *self.flags.get(name, ()),
                *self.per_worker.get(launch.worker_index, {}).get(name, ()),
                *self.per_instance.get(launch.instance, {}).get(name, ()),
            ]
            commands.append(Command(name, tuple(base + args + extra)))
        return commands


def _write_atomic(path: Path, data: bytes) -> None:
    """Temporary name, fsync, rename (what the real nodes promise)."""
    write_bytes(path, data, replace=True)


def _on_stop_signal(signum: int, frame: Any) -> None:
    """SIGINT/SIGTERM: finish the loop cleanly."""
    global _stop_requested
    _stop_requested = True


def _spawn_grandchild(escape: bool, pid_file: str | None) -> None:
    """Leave a grandchild that ignores SIGINT/SIGTERM (optionally in its own session)."""
    argv = [sys.executable, '-c', _GRANDCHILD_CODE, *([pid_file] if pid_file else [])]
    subprocess.Popen(argv, start_new_session=escape)


def _hold_shm_segment(shm_dir: Path) -> list[Any]:
    """A Fast DDS-like segment and its flocked `_el` lock, open till death, never removed.

    Like a node that is killed, this leaves both files behind for the supervisor to clean.
    """
    shm_dir.mkdir(parents=True, exist_ok=True)
    name = f'fastrtps_standin_{os.getpid()}'
    segment = open(shm_dir / name, 'wb')  # noqa: SIM115 - held open until the process dies
    lock = open(shm_dir / f'{name}_el', 'wb')  # noqa: SIM115
    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return [segment, lock]


class _Recorder:
    """Writes one run every run_every_s: a partial MCAP grows, then both files get final names."""

    def __init__(self, output_dir: Path, run_every_s: float) -> None:
        self.output_dir = output_dir
        self.run_every_s = run_every_s
        self.count = 0
        self._begin(time.monotonic())

    def _begin(self, now: float) -> None:
        self.count += 1
        self.run_id = f'run_{int(time.time() * 1000)}_{os.getpid()}_{self.count:04d}'
        self.started = now
        self.partial = self.output_dir / f'.{self.run_id}.mcap.partial'
        with open(self.partial, 'wb') as out:
            out.write(MCAP_MAGIC + b'stand-in chunk')

    def finish(self) -> None:
        """Close the run in progress under its final names."""
        with open(self.partial, 'ab') as out:
            out.write(b' summary ' + MCAP_MAGIC)
            out.flush()
            os.fsync(out.fileno())
        publish(self.partial, self.output_dir / f'{self.run_id}.mcap', replace=True)
        record = {'run_id': self.run_id, 'footholds': [{'index': i} for i in range(4)]}
        _write_atomic(self.output_dir / f'{self.run_id}.json', json.dumps(record).encode())

    def step(self, now: float) -> None:
        if now - self.started >= self.run_every_s:
            self.finish()
            self._begin(now)


def _status(sim_time_s: float, started: int, completed: int, footholds: int) -> SupervisorStatus:
    """A status as the robot supervisor node writes it (the shared schema)."""
    return SupervisorStatus(
        wall_time=time.time(),
        sim_time_s=sim_time_s,
        runs_started=started,
        runs_completed=completed,
        footholds_recorded=footholds,
        current_run_id=f'run_{started}',
        last_stop_reason=None,
    )


def main(argv: list[str] | None = None) -> int:
    """Behave like one graph node as the flags say."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--role', choices=['simulator', 'robot_supervisor', 'recorder'])
    parser.add_argument('--status-file')
    parser.add_argument('--output-dir')
    parser.add_argument('--sim-rate', type=float, default=3.0, help='sim s per wall s')
    parser.add_argument('--footholds-per-s', type=float, default=20.0)
    parser.add_argument('--run-every', type=float, default=0.5, help='wall s per run')
    parser.add_argument('--status-every', type=float, default=0.05)
    parser.add_argument('--start-delay', type=float, default=0.0)
    parser.add_argument('--exit-after', type=float)
    parser.add_argument('--exit-code', type=int, default=1)
    parser.add_argument('--freeze-after', type=float, help='stop writing status, stay alive')
    parser.add_argument('--stop-self-after', type=float, help='SIGSTOP itself')
    parser.add_argument('--ignore-signals', action='store_true')
    parser.add_argument('--grandchild', action='store_true')
    parser.add_argument('--escape-grandchild', action='store_true')
    parser.add_argument('--grandchild-pid-file')
    parser.add_argument('--ready-file', help='written once the signal handlers are set')
    parser.add_argument('--shm-segment-dir', help='leave a Fast DDS-like segment there')
    parser.add_argument('--say-at-exit', help='a line to print on the way out (any exit)')
    args = parser.parse_args(argv)
    if args.say_at_exit:
        atexit.register(print, args.say_at_exit, flush=True)

    handler = signal.SIG_IGN if args.ignore_signals else _on_stop_signal
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    if args.ready_file:
        _write_atomic(Path(args.ready_file), str(os.getpid()).encode())
    if args.grandchild or args.escape_grandchild:
        _spawn_grandchild(args.escape_grandchild, args.grandchild_pid_file)
    held = _hold_shm_segment(Path(args.shm_segment_dir)) if args.shm_segment_dir else []
    time.sleep(args.start_delay)
    start = time.monotonic()
    recorder = None
    if args.role == 'recorder' and args.output_dir:
        Path(args.output_dir).mkdir(parents=True, exist_ok=True)
        recorder = _Recorder(Path(args.output_dir), args.run_every)
    last_status = float('-inf')
    while not _stop_requested:
        now = time.monotonic()
        elapsed = now - start
        if args.exit_after is not None and elapsed >= args.exit_after:
            # Like a real node, say why on the way out: the supervisor shows this line.
            print(
                f'{args.role}: exiting with code {args.exit_code} (--exit-after)',
                file=sys.stderr,
                flush=True,
            )
            return args.exit_code
        if args.stop_self_after is not None and elapsed >= args.stop_self_after:
            args.stop_self_after = None
            os.kill(os.getpid(), signal.SIGSTOP)
        frozen = args.freeze_after is not None and elapsed >= args.freeze_after
        if args.status_file and not frozen and now - last_status >= args.status_every:
            runs = int(elapsed / args.run_every)
            write_status(
                Path(args.status_file),
                _status(
                    elapsed * args.sim_rate, runs + 1, runs, int(elapsed * args.footholds_per_s)
                ),
            )
            last_status = now
        if recorder is not None:
            recorder.step(now)
        time.sleep(_LOOP_S)
    if recorder is not None:
        recorder.finish()
    del held  # closed at exit; the files stay, as a killed node's do
    return 0


if __name__ == '__main__':
    sys.exit(main())
