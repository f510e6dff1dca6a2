"""One source for the default DDS profile (env.sh asks Python) and the install folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from process_supervisor import ros_environment
from process_supervisor.errors import InputError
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


def test_a_missing_profile_is_the_package_error_and_one_line_from_its_shell(
    tmp_path: Path,
) -> None:
    """Library code raises InputError; only the shell env.sh runs turns it into an exit code."""
    missing = tmp_path / 'gone.xml'
    with pytest.raises(InputError, match='gone.xml does not exist'):
        ros_environment.dds_profile_path(
            {ros_environment.DDS_PROFILE_OVERRIDE_VARIABLE: str(missing)}
        )
    result = subprocess.run(
        [sys.executable, '-m', 'process_supervisor.dds_profile_cli'],
        capture_output=True,
        text=True,
        env={**os.environ, ros_environment.DDS_PROFILE_OVERRIDE_VARIABLE: str(missing)},
        timeout=TIMEOUT_S,
    )
    assert result.returncode == InputError.exit_code and not result.stdout
    assert result.stderr.startswith('foothold: error: Fast DDS profile'), result.stderr
    assert len(result.stderr.splitlines()) == 1, result.stderr
