"""The environment every ROS process of the project starts with: loopback DDS, own domain."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from process_supervisor.errors import InputError

# The one definition of the default DDS profile, shipped inside this package so an installed
# copy needs no checkout (env.sh asks this module for it).
DEFAULT_DDS_PROFILE = Path(__file__).with_name('fastdds_loopback.xml')
# Users on a robot network point this variable at their own Fast DDS profile.
DDS_PROFILE_OVERRIDE_VARIABLE = 'FOOTHOLD_DDS_PROFILE'
RMW_IMPLEMENTATION = 'rmw_fastrtps_cpp'


def dds_profile_path(environ: Mapping[str, str] | None = None) -> Path:
    """Return the Fast DDS profile to use: the user's override or the loopback profile.

    Raises InputError if the profile it names is not a file.
    """
    environ = os.environ if environ is None else environ
    path = Path(environ.get(DDS_PROFILE_OVERRIDE_VARIABLE) or DEFAULT_DDS_PROFILE)
    if not path.is_file():
        raise InputError(
            f'Fast DDS profile {path} does not exist; unset {DDS_PROFILE_OVERRIDE_VARIABLE} '
            f'to use the loopback profile {DEFAULT_DDS_PROFILE}.'
        )
    return path


def ros_environment(
    domain_id: int | None = None, base: Mapping[str, str] | None = None
) -> dict[str, str]:
    """Return a copy of `base` (default os.environ) set up for a project ROS process."""
    env = dict(os.environ if base is None else base)
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(dds_profile_path(env))
    env['RMW_IMPLEMENTATION'] = RMW_IMPLEMENTATION
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    return env
