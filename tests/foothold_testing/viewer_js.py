"""Decode a bag with Foxglove's JavaScript libraries (tests/viewer_js), as the viewer does.

The npm packages are pinned by tests/viewer_js/package-lock.json and installed with `npm ci`
into tests/viewer_js/node_modules (git-ignored) the first time, or when the lock changed.
Without node or npm the caller's test is skipped, saying so.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

PACKAGE_DIR = Path(__file__).resolve().parents[1] / 'viewer_js'
NPM_CI_TIMEOUT_S = 300.0
DECODE_TIMEOUT_S = 120.0


def _installed() -> bool:
    """node_modules was installed from the current lock (npm writes its copy of the lock)."""
    marker = PACKAGE_DIR / 'node_modules' / '.package-lock.json'
    lock = PACKAGE_DIR / 'package-lock.json'
    return marker.is_file() and marker.stat().st_mtime >= lock.stat().st_mtime


def ensure_packages() -> None:
    """`npm ci` in tests/viewer_js unless its node_modules is current; skip without node."""
    missing = [tool for tool in ('node', 'npm') if shutil.which(tool) is None]
    if missing:
        pytest.skip(
            f'{" and ".join(missing)} not on PATH: the Foxglove JS decoding check needs them'
        )
    if _installed():
        return
    done = subprocess.run(
        ['npm', 'ci', '--no-audit', '--no-fund', '--loglevel=error'],
        cwd=PACKAGE_DIR,
        capture_output=True,
        text=True,
        timeout=NPM_CI_TIMEOUT_S,
    )
    assert done.returncode == 0, f'npm ci in {PACKAGE_DIR} failed:\n{done.stderr}'


def decode_bag(bag: Path) -> dict[str, Any]:
    """The report of tests/viewer_js/decode_bag.js for `bag` (see that script)."""
    ensure_packages()
    done = subprocess.run(
        ['node', str(PACKAGE_DIR / 'decode_bag.js'), str(bag)],
        capture_output=True,
        text=True,
        timeout=DECODE_TIMEOUT_S,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)
