"""One source for the default DDS profile (env.sh asks Python) and the install folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from process_supervisor import ros_environment
from process_supervisor.graph import COLCON_PREFIX_VARIABLE

TIMEOUT_S = 60


def _python(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, '-c', code],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=TIMEOUT_S,
    )


def test_defaults_come_from_the_package_and_the_sourced_install(tmp_path: Path) -> None:
    """No checkout is guessed: the profile ships in the package, the install is the sourced one."""
    result = _python(
        'from process_supervisor import ros_environment as r, graph as g;'
        'print(r.DEFAULT_DDS_PROFILE, g.DEFAULT_INSTALL_DIR)',
        **{COLCON_PREFIX_VARIABLE: f'{tmp_path}:/elsewhere'},
    )
    profile, install = result.stdout.split()
    assert Path(profile) == Path(ros_environment.__file__).with_name('fastdds_loopback.xml')
    assert Path(profile).is_file() and install == str(tmp_path), result.stderr
    assert not hasattr(ros_environment, 'REPO_ROOT')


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
