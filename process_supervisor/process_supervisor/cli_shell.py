"""The one error convention of every `foothold` subcommand (docs/reliability.md).

- one line on stderr, `foothold <command>: error: <what is wrong>; <what to do>`;
- exit code 2 for bad usage or input, 1 for a run that failed, 130 on Ctrl-C, no traceback;
- nothing half-made: an output folder the command created is removed again if the command
  failed and left it empty.

Library code raises its package's errors; each error type carries `exit_code` (2 by default,
1 for failures of a run). This shell turns them, OSError and KeyboardInterrupt into the exit
code and the line. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a process ended by Ctrl-C
SEED_MAX = 2**32 - 1  # numpy SeedSequence / default_rng accept [0, 2**32) for a plain seed
# Commands whose --out names a file; every other --out names a folder.
FILE_OUTPUT_COMMANDS = frozenset(
    {'foothold dataset build', 'foothold report', 'foothold bag export'}
)


class UsageError(Exception):
    """A flag value the shell refuses before the command runs (exit code 2)."""

    exit_code = EXIT_USAGE


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (with where to look) instead of the usage."""

    def error(self, message: str) -> NoReturn:
        """Print `prog: error: message; see prog --help` and exit with code 2."""
        self.exit(EXIT_USAGE, f'{self.prog}: error: {message}; see {self.prog} --help\n')


def command_name(args: argparse.Namespace) -> str:
    """'foothold terrain generate' from the parsed subcommand names."""
    words = ['foothold', getattr(args, 'command', '') or '']
    words += [
        str(v)
        for k, v in sorted(vars(args).items())
        if k.endswith('_command') and isinstance(v, str)
    ]
    return ' '.join(w for w in words if w)


def check_arguments(args: argparse.Namespace, prog: str) -> None:
    """Refuse non-finite numbers, out-of-range seeds and an --out that cannot be written."""
    for name, value in vars(args).items():
        values = value if isinstance(value, list | tuple) else [value]
        flag = '--' + name.replace('_', '-')
        for item in values:
            if isinstance(item, float) and not math.isfinite(item):
                raise UsageError(f'{flag} {item} is not a finite number; pass a real value')
        if name == 'seed' and isinstance(value, int) and not 0 <= value <= SEED_MAX:
            raise UsageError(f'--seed {value} is out of range; pass an integer in [0, {SEED_MAX}]')
    out = getattr(args, 'out', None)
    if isinstance(out, str | os.PathLike):
        check_output_path(Path(out), is_file=prog in FILE_OUTPUT_COMMANDS)


def _first_existing(path: Path) -> Path:
    """The path itself or its nearest ancestor that exists."""
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_output_path(out: Path, *, is_file: bool) -> None:
    """UsageError unless `out` (a folder, or a file when is_file) can be created and written."""
    folder = out.parent if is_file else out
    existing = _first_existing(folder)
    if not existing.is_dir():
        raise UsageError(
            f'--out {out}: {existing} is a file, not a folder; choose an --out in a folder'
        )
    try:  # a real probe: os.access says yes to root even on a read-only place
        fd, probe = tempfile.mkstemp(prefix='.foothold-write-probe-', dir=existing)
    except OSError as err:
        raise UsageError(
            f'--out {out}: cannot write in {existing} ({err.strerror}); choose a writable place'
        ) from None
    os.close(fd)
    os.unlink(probe)


def _is_empty_tree(path: Path) -> bool:
    """True if `path` is a folder holding no files (empty sub-folders only)."""
    return path.is_dir() and not any(p.is_file() or p.is_symlink() for p in path.rglob('*'))


@contextmanager
def no_half_made_output(args: argparse.Namespace, prog: str) -> Iterator[list[bool]]:
    """Remove the output folders the command created if it fails and leaves them empty.

    Yields a one-element list; the caller sets it to [True] when the command succeeded.
    """
    out = getattr(args, 'out', None)
    created: Path | None = None
    if isinstance(out, str | os.PathLike):
        folder = Path(out).absolute()
        folder = folder.parent if prog in FILE_OUTPUT_COMMANDS else folder
        top = folder
        while not top.parent.exists() and top.parent != top.parent.parent:
            top = top.parent
        created = None if top.exists() else top
    succeeded = [False]
    try:
        yield succeeded
    finally:
        if created is not None and not succeeded[0] and _is_empty_tree(created):
            shutil.rmtree(created, ignore_errors=True)


def _say(prog: str, message: str) -> None:
    print(f'{prog}: error: {message}', file=sys.stderr)


def run_command(handler: Callable[[argparse.Namespace], Any], args: argparse.Namespace) -> int:
    """Run one subcommand under the convention; returns its exit code."""
    prog = command_name(args)
    try:
        check_arguments(args, prog)
        with no_half_made_output(args, prog) as succeeded:
            code = int(handler(args) or EXIT_OK)
            succeeded[0] = code == EXIT_OK
        return code
    except KeyboardInterrupt:
        print(
            f'{prog}: interrupted (Ctrl-C); files under their final names are whole, '
            'temporaries were removed',
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except OSError as err:
        where = f'{err.filename}: ' if err.filename else ''
        _say(prog, f'{where}{err.strerror or err}; check the path and free space')
        return EXIT_FAILED
    except Exception as err:
        code = getattr(err, 'exit_code', None)
        if not isinstance(code, int):
            raise  # not an error raised on purpose: a bug, keep its traceback
        _say(prog, ' '.join(str(err).split()))
        return code
