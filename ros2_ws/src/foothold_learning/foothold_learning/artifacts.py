"""Write output files whole or not at all, refuse to overwrite unless told to; find model files."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from foothold_learning.errors import ModelFileError, OutputExistsError
from foothold_msgs_py.atomic_file import FinalNameTakenError
from foothold_msgs_py.atomic_file import atomic_path as shared_atomic_path

MAX_DETAIL_CHARS = 160  # of a library's error message quoted in one line


def check_writable(path: Path, overwrite: bool) -> None:
    """Raise OutputExistsError if path exists and overwriting was not asked for."""
    if path.exists() and not overwrite:
        raise OutputExistsError(f'{path} exists; remove it or pass --overwrite')


@contextmanager
def atomic_path(path: str | Path, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary sibling path; on success it is fsynced and published as `path`.

    Without overwrite the publish is a hard link, so of two writers racing for one name
    exactly one wins and the other gets OutputExistsError (foothold_msgs_py.atomic_file).
    """
    path = Path(path)
    check_writable(path, overwrite)
    try:
        with shared_atomic_path(path, replace=overwrite) as tmp:
            yield tmp
    except FinalNameTakenError as err:
        raise OutputExistsError(
            f'{path} appeared while writing (another writer?); it was '
            'not overwritten: remove it or pass --overwrite'
        ) from err


def model_files(directory: str | Path, model: str, *names: str) -> list[Path]:
    """The paths of one model's files in `directory`; ModelFileError if any is missing."""
    paths = [Path(directory) / name for name in names]
    if not all(path.is_file() for path in paths):
        raise ModelFileError(
            f'{directory} has no {" + ".join(names)}; run '
            f'`foothold train DATASET --model {model} --out DIR` first'
        )
    return paths


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and paths so json.dump accepts them."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json(path: str | Path, payload: dict, overwrite: bool = False) -> Path:
    """Write a JSON document atomically (indent 2, sorted keys for stable diffs)."""
    with atomic_path(path, overwrite) as tmp:
        tmp.write_text(json.dumps(_jsonable(payload), indent=2, sort_keys=True) + '\n')
    return Path(path)


def read_json(path: str | Path) -> dict:
    """Read a JSON document written by write_json; ModelFileError if it is not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except (ValueError, UnicodeDecodeError) as err:  # JSONDecodeError is a ValueError
        raise ModelFileError(unreadable_file(path, err)) from err


def unreadable_file(path: str | Path, err: BaseException) -> str:
    """One line for an output of a foothold command that cannot be read back."""
    lines = str(err).strip().splitlines()
    detail = f'{type(err).__name__}: {lines[0]}' if lines else type(err).__name__
    return (
        f'{path} cannot be read ({detail[:MAX_DETAIL_CHARS]}); it is truncated, corrupt or '
        'not written by foothold: write it again with the command that made it '
        '(e.g. `foothold train`)'
    )
