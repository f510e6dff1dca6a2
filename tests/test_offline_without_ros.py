"""Building datasets, reading bags and verifying runs import no ROS (rclpy blocked)."""

from __future__ import annotations

import subprocess
import sys

# Top-level names an offline module must not import (ROS client library and generated types).
BLOCKED = ('rclpy', 'rosidl_runtime_py', 'geometry_msgs', 'std_msgs', 'builtin_interfaces')
OFFLINE_MODULES = (
    'foothold_learning.dataset',
    'foothold_learning.dataset.builder',
    'foothold_recorder.recording',
    'foothold_recorder.bag',
    'foothold_recorder.bag_recording',
    'foothold_recorder.run_session',
    'process_supervisor.verify',
    'foothold_msgs_py.twist_cdr',
)
IMPORT_TIMEOUT_S = 120

_PROGRAM = f"""
import importlib, sys

class RefuseRos:
    def find_spec(self, name, path=None, target=None):
        top = name.split('.')[0]
        if top in {BLOCKED!r} or name.startswith('foothold_msgs.msg'):
            raise ImportError(f'{{name}} is blocked: offline code must not need ROS')

sys.meta_path.insert(0, RefuseRos())
for module in {OFFLINE_MODULES!r}:
    importlib.import_module(module)
print('imported', len({OFFLINE_MODULES!r}))
"""


def test_offline_modules_import_with_rclpy_blocked() -> None:
    result = subprocess.run(
        [sys.executable, '-c', _PROGRAM], capture_output=True, text=True, timeout=IMPORT_TIMEOUT_S
    )
    assert result.returncode == 0, result.stderr
    assert f'imported {len(OFFLINE_MODULES)}' in result.stdout


def test_the_blocker_does_block() -> None:
    program = _PROGRAM.replace(repr(OFFLINE_MODULES), repr(('foothold_recorder.topics',)))
    result = subprocess.run(
        [sys.executable, '-c', program], capture_output=True, text=True, timeout=IMPORT_TIMEOUT_S
    )
    assert result.returncode != 0 and 'is blocked' in result.stderr
