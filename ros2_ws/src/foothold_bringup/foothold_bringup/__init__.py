"""Bring-up of the collection graph: its three nodes composed into one process."""
