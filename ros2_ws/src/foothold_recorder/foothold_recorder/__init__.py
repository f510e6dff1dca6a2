"""Recorder node (JSON + MCAP per run) and MCAP bag player."""
