"""pybullet, imported with its build banner kept off stderr.

pybullet's C code prints `pybullet build time: ...` to file descriptor 2 when it is first
imported; a CLI error (docs/reliability.md) must be the only line on stderr. Import errors
still raise as usual; only what the C code writes during the import is dropped.
"""

from __future__ import annotations

import os
import sys


def _import_without_banner():
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, 'w') as null:
            os.dup2(null.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


pybullet = _import_without_banner()
