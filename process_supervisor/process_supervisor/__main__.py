"""`python -m process_supervisor collect ...` (the project CLI registers the same command)."""

from __future__ import annotations

import sys

from process_supervisor.cli import main

sys.exit(main())
