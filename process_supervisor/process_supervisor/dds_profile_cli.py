"""`python -m process_supervisor.dds_profile_cli`: print the Fast DDS profile (env.sh asks).

The shell of ros_environment.dds_profile_path: its error becomes one line and its exit code.
"""

from __future__ import annotations

import sys

from process_supervisor.errors import ProcessSupervisorError
from process_supervisor.ros_environment import dds_profile_path


def main() -> int:
    """Print the profile's path; one line on stderr and the error's exit code if it is bad."""
    try:
        print(dds_profile_path())
    except ProcessSupervisorError as err:
        print(f'foothold: error: {err}', file=sys.stderr)
        return err.exit_code
    return 0


if __name__ == '__main__':
    sys.exit(main())
