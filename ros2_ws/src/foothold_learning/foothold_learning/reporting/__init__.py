"""Reporting: figures, markdown tables and the `foothold report` HTML page."""
