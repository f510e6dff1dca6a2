"""The one file-mode policy of every Foothold output (docs/reliability.md).

Every file a Foothold tool or node writes gets the mode `open()` would give it: 0666 minus
the umask (0644 with the usual umask 022). Writers create their temporaries with mkstemp,
which makes 0600 files; they call `give_usual_mode(fd)` before renaming.
"""

from __future__ import annotations

import os

OPEN_MODE = 0o666


def usual_file_mode() -> int:
    """0666 minus the process umask."""
    umask = os.umask(0)
    os.umask(umask)
    return OPEN_MODE & ~umask


def give_usual_mode(fd: int) -> None:
    """Set the usual file mode on an open (temporary) file."""
    os.fchmod(fd, usual_file_mode())
