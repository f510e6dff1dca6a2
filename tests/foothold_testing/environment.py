"""Pytest plugin (pytest.ini): processes the tests start can import test support too.

pytest puts tests/ on its own sys.path (pytest.ini `pythonpath`); children such as Ray
workers unpickling a `StandInGraph`, or `python -c` drivers, find it through PYTHONPATH.
"""

from __future__ import annotations

import os
from pathlib import Path

TESTS_DIR = str(Path(__file__).resolve().parents[1])

_paths = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]
if TESTS_DIR not in _paths:
    os.environ['PYTHONPATH'] = os.pathsep.join([TESTS_DIR, *_paths])
