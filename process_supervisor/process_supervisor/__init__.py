"""Foothold process supervisor: spawns whole ROS graphs, watches them from outside, restarts."""

from __future__ import annotations
