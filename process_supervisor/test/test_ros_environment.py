"""One source for the checkout root and the default DDS profile (env.sh asks Python)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from process_supervisor.ros_environment import ROOT_VARIABLE

TIMEOUT_S = 60


def _python(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, '-c', code],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=TIMEOUT_S,
    )


def test_root_override_moves_the_defaults(tmp_path: Path) -> None:
    result = _python(
        'from process_supervisor import ros_environment as r, graph as g;'
        'print(r.REPO_ROOT, r.DEFAULT_DDS_PROFILE, g.DEFAULT_INSTALL_DIR)',
        **{ROOT_VARIABLE: str(tmp_path)},
    )
    assert result.stdout.split() == [
        str(tmp_path),
        str(tmp_path / 'config' / 'fastdds_loopback.xml'),
        str(tmp_path / 'ros2_ws' / 'install'),
    ], result.stderr


def test_env_sh_takes_the_profile_from_python(tmp_path: Path) -> None:
    profile = tmp_path / 'robot.xml'
    profile.write_text('<profiles/>\n')
    root = Path(__file__).resolve().parents[2]
    result = subprocess.run(
        ['bash', '-c', f'source {root}/env.sh && echo "$FASTRTPS_DEFAULT_PROFILES_FILE"'],
        capture_output=True,
        text=True,
        env={**os.environ, 'FOOTHOLD_DDS_PROFILE': str(profile)},
        timeout=TIMEOUT_S,
    )
    assert result.stdout.strip() == str(profile), result.stderr
