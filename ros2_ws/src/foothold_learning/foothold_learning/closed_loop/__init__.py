"""Closed loop: foothold scorers for selection, the scorer service and `foothold walk-eval`."""
